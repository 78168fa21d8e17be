"""Whether a run file already holds a finished run of a scenario, so that ``paper`` and
``sweep`` reuse it instead of running it again."""

from .. import __version__
from ..scenario import simulation_text

__all__ = ["file_state", "finished"]


def file_state(path, scenario):
    """What a run file says of itself: ``(steps, wall seconds, how it ended or None,
    last t, whether it has ``scenario``'s settings)``. A file written by another version
    of the package does not have them: the defaults of keys the text leaves out may differ.

    Raises OSError, KeyError, IndexError or ValueError (a scenario that is not TOML) for a
    file that is not a readable run file.
    """
    import h5py

    with h5py.File(path, "r") as f:
        t = f["history/t"]
        ended = str(f.attrs["ended"]) if "ended" in f.attrs else None
        same = (str(f.attrs.get("version", "")) == __version__
                and simulation_text(str(f.attrs.get("scenario"))) == simulation_text(scenario.text))
        return t.shape[0] - 1, float(f.attrs.get("wall_seconds", 0.0)), ended, float(t[-1]), same


def finished(path, scenario):
    """``(steps, wall seconds, how it ended)`` of ``path`` if it is a run of ``scenario``
    that ended by itself, else None.

    A run ends by itself when it reached t_end (``"done"``) or its solver stopped it
    (``"error: ..."``: the tissue vanished, the front would cross itself or reach the
    edge of D, a solver did not converge), which a rerun of the same code would only
    repeat (after a fix, ``--rerun``); an interrupted or crashed run is run again.
    Scenarios that differ only in how the paper shows them
    (:data:`~phasetumour.scenario.PRESENTATION_KEYS`) are the same run.
    """
    try:
        steps, seconds, ended, _, same = file_state(path, scenario)
    except (OSError, KeyError, IndexError, ValueError):  # ValueError: not TOML
        return None
    if same and ended is not None and (ended == "done" or ended.startswith("error:")):
        return steps, seconds, ended
    return None
