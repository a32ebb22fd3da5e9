"""Drake's benign parser warnings are dropped and said once; every other warning shows."""

import logging

from toolbox.manipulation.robot import drake_log

BENIGN_LINES = [
    "/r/panda.urdf:48: warning: The tag 'safety_controller' found as a child of 'joint' is currently unsupported and will be ignored.",
    "/r/panda.urdf:75: warning: The tag 'safety_controller' found as a child of 'joint' is currently unsupported and will be ignored.",
    "/r/panda.urdf:321: warning: Drake only supports the mimic element for single-dof joints. The joint 'f2' (with 0 dofs) is attempting to mimic joint 'f1' (with 0 dofs). The mimic element will be ignored.",
    "/r/panda.urdf:219: warning: While re-expressing as central inertia: Failure at unit_inertia.h:104 in SetFromRotationalInertia(): condition 'mass > 0' failed.",
]


def test_benign_parser_warnings_are_dropped_and_said_once_per_file_and_kind(caplog):
    drake = logging.getLogger("drake")
    drake_log.install()
    drake_log.install()  # once per process, however often it is called
    assert drake.filters.count(drake_log._FILTER) == 1
    with caplog.at_level(logging.INFO):
        for line in BENIGN_LINES:
            drake.warning(line)
        drake.warning("/r/panda.urdf:9: warning: a joint's limits are swapped")
    shown = [r.getMessage() for r in caplog.records if r.name == "drake"]
    assert shown == ["/r/panda.urdf:9: warning: a joint's limits are swapped"]
    said = [r.getMessage() for r in caplog.records if r.name == "toolbox.manipulation.robot"]
    assert len(said) == 3 and all("/r/panda.urdf" in s for s in said)
    assert sorted(s.split(": ")[1].split(" in ")[0] for s in said) == sorted(drake_log.BENIGN)


def test_parsing_a_robot_prints_no_benign_warning(capfd):
    from toolbox.manipulation.robot.plant import build_robot_diagram

    build_robot_diagram()
    assert "WARNING:drake" not in capfd.readouterr().err
