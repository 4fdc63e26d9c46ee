"""LifeFish: life-like fish animation from the two-stage stochastic model.

``core`` runs with numpy alone; ``blender`` is the extension's bpy layer and
is imported only when Blender registers the add-on, so the command line
works without Blender.
"""

CLI_COMMAND = "lifefish"
"""The name of ``blender -c <name> ...`` (``bpy.utils.register_cli_command``)."""

_cli_handle = None


def _run_cli(argv):
    """``blender -b -c lifefish ARGS``: the same command line as the module."""
    from . import cli
    return cli.main(list(argv))


def register():
    """Register the Blender classes, then the command-line command."""
    global _cli_handle
    import bpy
    from . import blender
    blender.register()
    _cli_handle = bpy.utils.register_cli_command(CLI_COMMAND, _run_cli)


def unregister():
    """Undo :func:`register`, in reverse order."""
    global _cli_handle
    import bpy
    from . import blender
    if _cli_handle is not None:
        bpy.utils.unregister_cli_command(_cli_handle)
        _cli_handle = None
    blender.unregister()
