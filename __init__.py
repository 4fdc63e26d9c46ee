"""LifeFish: the extension's entry point; the add-on lives in lifefish_addon."""

from . import lifefish_addon


def register():
    lifefish_addon.register()


def unregister():
    lifefish_addon.unregister()
