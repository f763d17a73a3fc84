"""A study case's key names its files (runs/<name>.npz, figures/<name>.png): plain file-name words only."""

from __future__ import annotations

import pytest

from hydro.studies import force, impedance
from hydro.studies.cases import case_name


def test_every_study_case_has_a_plain_file_name() -> None:
    grid, sweeps = force.study_cases()
    for case in [*grid, *sweeps, *force.thesis_cases(), *impedance.study_cases()]:
        name = case_name(case.key)
        assert "/" not in name and " " not in name, name


@pytest.mark.parametrize("part", ["beta_2 / 5", "k_e_hat_0 = 10 k_e", "a/b", ""])
def test_a_label_that_would_make_a_folder_or_a_space_is_refused(part: str) -> None:
    with pytest.raises(ValueError, match="case key part"):
        case_name(("direct_gains", part))
