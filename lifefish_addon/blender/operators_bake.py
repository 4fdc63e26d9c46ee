"""The Bake and Clear Bake operators.

In the UI the bake is modal: a timer advances a :class:`bake.BakeRun` one
chunk at a time, the window shows the progress and ESC cancels, leaving the
scene as it was. Called from a script or headless (``bpy.app.background``,
where timers never fire) the bake runs synchronously (``bake.bake`` prints
progress lines in background mode).
"""

import time

import bpy
from bpy.props import BoolProperty

from ..core.parameters import ParameterError
from ..core.presets import PresetError
from . import bake, jobs

_INPUT_ERRORS = (bake.BakeError, ParameterError, PresetError)
_TIMER_INTERVAL_S = 0.01


def prepare_job(scene):
    """The validated job of a scene's settings; raises one of the input
    errors (BakeError, ParameterError, PresetError) on bad settings."""
    job, notes = jobs.job_from_scene(scene)
    bake.validate_job(job)
    return job, notes


def record_bake(scene, result):
    """Note what was baked, and when, in the scene's settings."""
    stamp = time.strftime("%Y-%m-%d %H:%M")
    scene.lifefish.last_bake = f"{result.summary()} ({stamp})"


class LIFEFISH_OT_bake(bpy.types.Operator):
    """Simulate the listed fish and key their motion and caudal fin on every
    frame of the range, into their own LifeFish actions"""

    bl_idname = "lifefish.bake"
    bl_label = "Bake"
    bl_options = {'REGISTER', 'UNDO'}

    _run = None
    _timer = None

    def execute(self, context):
        try:
            job, notes = prepare_job(context.scene)
            for note in notes:
                self.report({'INFO'}, note)
            result = bake.bake(job)
        except _INPUT_ERRORS as error:
            self.report({'ERROR'}, str(error))
            return {'CANCELLED'}
        record_bake(context.scene, result)
        self.report({'INFO'}, result.summary())
        return {'FINISHED'}

    def invoke(self, context, _event):
        if bpy.app.background or context.window is None:
            return self.execute(context)
        try:
            job, notes = prepare_job(context.scene)
            self._run = bake.BakeRun(job)
        except _INPUT_ERRORS as error:
            self.report({'ERROR'}, str(error))
            return {'CANCELLED'}
        for note in notes:
            self.report({'INFO'}, note)
        window_manager = context.window_manager
        window_manager.progress_begin(0.0, 1.0)
        self._timer = window_manager.event_timer_add(
            _TIMER_INTERVAL_S, window=context.window)
        window_manager.modal_handler_add(self)
        self._show_status(context, 0.0)
        return {'RUNNING_MODAL'}

    def modal(self, context, event):
        if event.type == 'ESC':
            self._run.cancel()
            self._end(context)
            self.report({'WARNING'}, "Bake cancelled; nothing was changed")
            return {'CANCELLED'}
        if event.type != 'TIMER':
            return {'RUNNING_MODAL'}
        try:
            progress = self._run.step()
            if not self._run.done:
                context.window_manager.progress_update(progress)
                self._show_status(context, progress)
                return {'RUNNING_MODAL'}
            result = self._run.finish()
            context.window_manager.progress_update(1.0)
        except _INPUT_ERRORS as error:
            self._run.cancel()
            self._end(context)
            self.report({'ERROR'}, str(error))
            return {'CANCELLED'}
        except BaseException:
            self._run.cancel()
            self._end(context)
            raise
        self._end(context)
        record_bake(context.scene, result)
        self.report({'INFO'}, result.summary())
        return {'FINISHED'}

    def _show_status(self, context, progress):
        if context.workspace is not None:
            context.workspace.status_text_set(
                f"LifeFish bake {100.0 * progress:.0f} %  (Esc: cancel)")

    def _end(self, context):
        window_manager = context.window_manager
        window_manager.event_timer_remove(self._timer)
        window_manager.progress_end()
        if context.workspace is not None:
            context.workspace.status_text_set(None)


class LIFEFISH_OT_clear_bake(bpy.types.Operator):
    """Remove what LifeFish baked and give the fish back their previous
    animation"""

    bl_idname = "lifefish.clear_bake"
    bl_label = "Clear Bake"
    bl_options = {'REGISTER', 'UNDO'}

    all_fish: BoolProperty(
        name="All Fish", default=True,
        description="Clear every listed fish, not only the active one")

    def execute(self, context):
        settings = context.scene.lifefish
        items = (list(settings.fish) if self.all_fish
                 else [settings.active_fish] if settings.active_fish else [])
        objects = []
        for item in items:
            for obj in (item.object, item.armature):
                if obj is not None and obj not in objects:
                    objects.append(obj)
        cleared = [obj.name for obj in objects if bake.clear_bake(obj)]
        if not cleared:
            self.report({'ERROR'}, "No LifeFish bake to clear")
            return {'CANCELLED'}
        settings.last_bake = ""
        self.report({'INFO'}, f"Cleared the bake of {', '.join(cleared)}")
        return {'FINISHED'}


classes = (
    LIFEFISH_OT_bake,
    LIFEFISH_OT_clear_bake,
)


register, unregister = bpy.utils.register_classes_factory(classes)
