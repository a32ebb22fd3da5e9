"""Progress off a terminal: a log line at the start, at least every 30 s, and at the end."""

import logging

from toolbox.progress import LoggedProgress, bar


class Clock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


def test_logged_progress_reports_every_interval_with_the_time_left(caplog):
    clock = Clock()
    with caplog.at_level(logging.INFO, logger="toolbox"):
        with LoggedProgress(None, total=10, desc="evaluating", unit="env", every_s=30, clock=clock) as p:
            for _ in range(4):
                clock.t += 10
                p.update()
    lines = [r.getMessage() for r in caplog.records]
    assert lines[0] == "evaluating: started (10 env)"
    assert lines[1] == "evaluating: 3/10 env in 30 s, about 70 s left"  # the first after 30 s
    assert lines[-1] == "evaluating: 4/10 env in 40 s, about 60 s left (done)"
    assert len(lines) == 3


def test_bar_off_a_terminal_iterates_and_logs(caplog):
    with caplog.at_level(logging.INFO, logger="toolbox"):
        items = list(bar(range(3), desc="fitting methods", unit="method", progress=False))
    assert items == [0, 1, 2]
    assert caplog.records[-1].getMessage().startswith("fitting methods: 3/3 method in")


def test_a_piped_run_shows_its_progress_on_stderr(tmp_path):
    import subprocess
    import sys

    from tests.test_pipeline import write

    scenario = write(tmp_path, train=12, test=8)
    done = subprocess.run([sys.executable, "-m", "toolbox.run", str(scenario), "--out", str(tmp_path / "out"),
                           "--workers", "1"], capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    progress = [line for line in done.stdout.splitlines() if ": started (" in line or "(done)" in line]
    assert progress, done.stdout  # a pipe is no terminal: the progress lines come as lines
    assert done.stderr == ""
    log = (tmp_path / "out" / "run.log").read_text()
    assert all(line.split(": ", 1)[-1] in log for line in progress)


def test_a_runs_lines_never_reach_a_root_handler_another_library_installed(tmp_path):
    import logging

    from toolbox.run import _setup_logging

    seen: list[str] = []

    class Catch(logging.Handler):
        def emit(self, record):
            seen.append(record.getMessage())

    root, catch = logging.getLogger(), Catch()
    root.addHandler(catch)  # as logging.basicConfig() by Drake's log sink would
    logger = logging.getLogger("toolbox")
    saved = logger.handlers[:], logger.propagate, logger.level
    try:
        handler = _setup_logging(tmp_path, verbose=False)
        logger.info("a line of the run")
        handler.close()
    finally:
        root.removeHandler(catch)
        logger.handlers[:], logger.propagate = saved[0], saved[1]
        logger.setLevel(saved[2])
    assert seen == [] and "a line of the run" in (tmp_path / "run.log").read_text()
