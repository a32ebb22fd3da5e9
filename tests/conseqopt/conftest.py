import pytest

from toolbox.conseqopt import GroupedProblem


@pytest.fixture(scope="session")
def grouped():
    """Paper-size synthetic problem: 310 train and a large held-out set."""
    problem = GroupedProblem(problem_seed=0)
    return problem.sample(310, random_state=1), problem.sample(600, random_state=2)
