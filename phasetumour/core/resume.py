"""Continue a run from its file (``run --resume``), to the bit.

Every snapshot a solver writes carries the step count and a checkpoint (its group
``resume``: what the solver's next step depends on besides the snapshot's fields), and is
marked ``complete`` once all of it is in the file; the previous snapshot's checkpoint is
dropped then, so the file holds one. A run continues from the last whole
snapshot: the history rows and any snapshot written after it are dropped, the stepper is
made from the scenario in the file and restored, and the steps that follow are the ones
the run would have taken had it never stopped.
"""

from dataclasses import dataclass

import h5py

from .. import __version__
from .errors import UserError
from .runfile import complete_snapshots, snapshot_arrays, unreadable


@dataclass
class Checkpoint:
    """The last whole snapshot of a run file with its checkpoint."""

    path: str
    text: str
    index: int
    t: float
    step: int
    arrays: dict
    resume_arrays: dict
    resume_attrs: dict
    previous_row: dict


def read_checkpoint(path):
    """The :class:`Checkpoint` to resume ``path`` from, or a :class:`UserError` saying
    in one line why it cannot be resumed (the file is not touched)."""
    def refuse(reason):
        return UserError(f"{path}: cannot resume: {reason}")

    try:
        f = h5py.File(path, "r")
    except FileNotFoundError:
        raise refuse("no such file") from None
    except OSError as exc:
        raise refuse(f"not a readable HDF5 file ({unreadable(exc)})") from None
    with f:
        try:
            if "scenario" not in f.attrs or "snapshots" not in f or "history" not in f:
                raise refuse("not a phasetumour run file")
            version = str(f.attrs.get("version", "?"))
            if version != __version__:
                raise refuse(f"written by phasetumour {version}, this is {__version__}")
            # only the last whole snapshot's checkpoint counts: older ones are dropped
            # as newer ones are written, and their space reused
            whole = complete_snapshots(f)
            if not whole or "resume" not in whole[-1] or "step" not in whole[-1].attrs:
                raise refuse("no whole snapshot with a checkpoint to continue from")
            last = whole[-1]
            step = int(last.attrs["step"])
            history = f["history"]
            if "t" not in history or history["t"].shape[0] < step + 1:
                raise refuse(f"its history ends before the snapshot at step {step}")
            resume = last["resume"]
            return Checkpoint(
                str(path), str(f.attrs["scenario"]), int(last.name.rsplit("/", 1)[1]),
                float(last.attrs["t"]), step, snapshot_arrays(last),
                {k: v[()] for k, v in resume.items()}, dict(resume.attrs),
                {k: float(v[step]) for k, v in history.items()})
        except (OSError, KeyError, ValueError) as exc:  # a damaged file
            raise refuse(f"damaged ({exc})") from None
