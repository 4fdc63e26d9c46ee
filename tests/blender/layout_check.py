"""Drawing LifeFish's panels, lists and menus without a screen.

A headless Blender has no UILayout to draw into, so ``CheckedLayout``
stands in for one: every call is checked against the real ``UILayout``
function's RNA (its parameter names, the icon names Blender knows), every
``prop``/``prop_search``/``template_list`` against the data's RNA
properties, and every ``operator``/``menu`` against what is registered;
then the call is recorded so tests can look at what a panel shows.
"""

from types import SimpleNamespace

import bpy

_UI = bpy.types.UILayout.bl_rna
_ICONS = frozenset(_UI.functions["label"].parameters["icon"].enum_items.keys())
_CHILD_LAYOUTS = ("row", "column", "box", "split", "grid_flow",
                  "column_flow")


class CheckedLayout:
    """A UILayout stand-in that validates and records each call."""

    def __init__(self, calls, parent=None):
        object.__setattr__(self, "calls", calls)
        object.__setattr__(self, "parent", parent)
        object.__setattr__(self, "settings", {})

    def __setattr__(self, name, value):
        assert name in _UI.properties.keys(), f"UILayout has no {name!r}"
        self.settings[name] = value

    def __getattr__(self, name):
        if name in self.settings:
            return self.settings[name]
        if name in _UI.properties.keys():
            return _UI.properties[name].default
        assert name in _UI.functions.keys(), f"UILayout has no {name!r}()"
        return lambda *args, **kwargs: self._call(name, args, kwargs)

    def alerted(self):
        """Whether this layout or one it is inside has ``alert`` set."""
        layout = self
        while layout is not None:
            if layout.settings.get("alert"):
                return True
            layout = layout.parent
        return False

    def _call(self, name, args, kwargs):
        parameters = list(_UI.functions[name].parameters.keys())
        named = dict(zip(parameters, args))
        for key in kwargs:
            assert key in parameters, f"UILayout.{name}() has no {key!r}"
        named.update(kwargs)
        for parameter in _UI.functions[name].parameters:
            if parameter.identifier not in named:
                named[parameter.identifier] = getattr(parameter, "default",
                                                      None)
        icon = named.get("icon", "NONE")
        assert icon in _ICONS, f"unknown icon {icon!r}"
        check = getattr(CheckedLayout, f"_check_{name}", None)
        result = check(self, named) if check else None
        call = SimpleNamespace(**named)
        call.function, call.layout, call.result = name, self, result
        self.calls.append(call)
        if name in _CHILD_LAYOUTS:
            return CheckedLayout(self.calls, self)
        return result

    def _check_prop(self, named):
        _check_property(named["data"], named["property"],
                        named.get("index", -1))

    def _check_prop_search(self, named):
        _check_property(named["data"], named["property"])
        _check_property(named["search_data"], named["search_property"])

    def _check_props_enum(self, named):
        _check_property(named["data"], named["property"])

    def _check_template_list(self, named):
        assert hasattr(bpy.types, named["listtype_name"]), \
            f"no UIList {named['listtype_name']!r}"
        _check_property(named["dataptr"], named["propname"])
        _check_property(named["active_dataptr"], named["active_propname"])

    def _check_menu(self, named):
        assert hasattr(bpy.types, named["menu"]), \
            f"no menu {named['menu']!r}"

    def _check_operator(self, named):
        module, name = named["operator"].split(".")
        operator = getattr(getattr(bpy.ops, module), name)
        rna = operator.get_rna_type()
        return OperatorSettings(rna)


class OperatorSettings:
    """What ``layout.operator()`` returns: only real properties settable."""

    def __init__(self, rna):
        object.__setattr__(self, "rna", rna)
        object.__setattr__(self, "values", {})

    def __setattr__(self, name, value):
        assert name in self.rna.properties.keys(), \
            f"{self.rna.identifier} has no property {name!r}"
        self.values[name] = value


def _check_property(data, name, index=-1):
    properties = data.bl_rna.properties
    assert name in properties.keys(), \
        f"{data.bl_rna.identifier} has no property {name!r}"
    if index >= 0:
        assert index < properties[name].array_length, \
            f"{name}[{index}] is out of range"


def draw(cls, function="draw", context=None):
    """Call a panel's or menu's draw function; returns the recorded calls."""
    calls = []
    owner = SimpleNamespace(layout=CheckedLayout(calls))
    getattr(cls, function)(owner, context or bpy.context)
    return calls


def draw_list_item(ui_list_cls, data, item, index):
    """Call a UIList's draw_item for one item; returns the recorded calls."""
    calls = []
    ui_list_cls.draw_item(None, bpy.context, CheckedLayout(calls), data, item,
                          0, data, "fish_index", index)
    return calls
