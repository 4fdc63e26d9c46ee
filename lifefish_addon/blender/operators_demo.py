"""The Add > LifeFish Aquarium operator (the demo scene)."""

import bpy
from bpy.props import BoolProperty, IntProperty, StringProperty

from ..core.parameters import ParameterError
from ..core.presets import PresetError
from . import demo_rig


class LIFEFISH_OT_add_aquarium(bpy.types.Operator):
    """Add a demo aquarium: a tank, food, camera, light and rigged fish,
    ready to bake"""

    bl_idname = "lifefish.add_aquarium"
    bl_label = "LifeFish Aquarium"
    bl_options = {'REGISTER', 'UNDO'}

    fish_count: IntProperty(name="Fish", default=6, min=1, soft_max=100,
                            description="How many fish to add")
    preset: StringProperty(name="Preset", default="",
                           description="Preset of every fish (empty: the "
                           "default parameters)")
    seed: IntProperty(name="Seed", default=0, min=0,
                      description="Fish i gets the seed seed + i")
    simple_shape: BoolProperty(
        name="Simple Shape", default=False,
        description="The paper's simple shape (an elongated ellipsoid with a "
        "small tail) instead of the fish mesh")

    def execute(self, context):
        try:
            created = demo_rig.build_aquarium(
                context.scene, fish_count=self.fish_count,
                preset=self.preset or None, seed=self.seed,
                simple_shape=self.simple_shape)
        except (PresetError, ParameterError) as error:
            self.report({'ERROR'}, str(error))
            return {'CANCELLED'}
        self.report({'INFO'}, f"Added an aquarium with "
                    f"{len(created['fish'])} fish")
        return {'FINISHED'}


def draw_add_menu(self, _context):
    self.layout.operator(LIFEFISH_OT_add_aquarium.bl_idname,
                         icon='OUTLINER_OB_ARMATURE')


classes = (
    LIFEFISH_OT_add_aquarium,
)


def register():
    for cls in classes:
        bpy.utils.register_class(cls)
    bpy.types.VIEW3D_MT_add.append(draw_add_menu)


def unregister():
    bpy.types.VIEW3D_MT_add.remove(draw_add_menu)
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
