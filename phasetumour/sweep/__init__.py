"""Parameter sweeps: a sweep file expanded into runs (:mod:`.plan`), run on a local pool
of processes or a Dask cluster (:mod:`.pool`, one picklable task per run in
:mod:`.task`), and a table of results (:mod:`.table`). The command is
:mod:`phasetumour.commands.sweep`."""
