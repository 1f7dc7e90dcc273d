"""Rerun's notebook viewer for endoplan's recordings: ``Plan.show()`` and ``Sweep.show()``.

The viewer is ``rerun_notebook.Viewer`` (``pip install "rerun-sdk[notebook]==0.36.3"``, the Rerun
version endoplan records with), an anywidget that runs Rerun's web viewer in the notebook's
output; the recording is handed to it whole (``Viewer.send_rrd``), so it needs no server.
"""

#: The one line that says what to install when the viewer is missing.
INSTALL = "Plan.show() and Sweep.show() need Rerun's notebook viewer: pip install \"rerun-sdk[notebook]==0.36.3\""

#: The viewer's size in pixels when none is given (Rerun's own notebook default width).
WIDTH, HEIGHT = 960, 640


def viewer(width=None, height=None):
    """A new notebook viewer of `width` × `height` pixels (or "auto"); `ModuleNotFoundError`
    with the one line of :data:`INSTALL` when ``rerun_notebook`` is not installed."""
    try:
        from rerun_notebook import Viewer
    except ImportError:
        raise ModuleNotFoundError(INSTALL, name="rerun_notebook") from None
    return Viewer(width=WIDTH if width is None else width, height=HEIGHT if height is None else height)


def show(widget, data):
    """Displays `widget` in the notebook's output (IPython's ``display``, when IPython runs)
    and sends it the recording `data` (the bytes of an .rrd file). Returns None, as Rerun's own
    ``notebook_show`` does: a returned widget would be displayed a second time when ``show()`` is
    the last line of a cell."""
    try:
        from IPython import get_ipython
        from IPython.display import display
    except ImportError:
        get_ipython = None
    if get_ipython is not None and get_ipython() is not None:
        display(widget)
    widget.send_rrd(bytes(data))
