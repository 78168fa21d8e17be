"""``converge``: the consistent coupling converges to the sharp-interface radius as
epsilon falls with h / epsilon fixed at 8 (docs/accuracy.md: order 3.1 from 0.2 to 0.05
at t = 0.5). The test runs 0.2 and 0.1 to t = 0.25 (measured: 4.98e-3, 1.08e-3, order
2.2) and asserts the order of a first-order-or-better scheme in epsilon."""

import numpy as np

from phasetumour.commands.converge import fitted_order, study

from shipped import RUNS


def test_converge_refuses_a_file_without_a_phase_field_table(capsys):
    from phasetumour.commands.cli import main

    assert main(["converge", str(RUNS / "stability-a0.65.toml"), "--epsilon", "0.1"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "phase_field: missing table" in err[0]


def test_the_consistent_coupling_converges_in_epsilon_at_fixed_h_over_epsilon(capsys):
    base, table, label = study(RUNS / "radial-a1-b1.toml", [0.2, 0.1], h_per_epsilon=8.0,
                               couplings=("consistent",), t_end=0.25, quiet=True)
    rows = table["consistent"]
    epsilons = [r[0] for r in rows]
    errors = [r[4] for r in rows]
    assert label == "radius error" and epsilons == [0.2, 0.1]
    assert all(r[1] <= r[0] / 8 for r in rows)  # h_fine rounded down to a level size
    order = fitted_order(epsilons, errors)
    print(f"errors {errors}, order {order:.2f}")
    assert errors[1] < errors[0] and order > 1.5
    assert np.all(np.array(errors) < 0.01)
