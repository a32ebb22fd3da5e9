"""Hostile scenario files: each is a located ScenarioError within limits of time and memory.

Every case is checked twice: ``load_scenario`` in process (fast, one line per problem, each
``FILE:LINE:COL: key: ...``), and ``python -m toolbox.run FILE --out DIR``, which must exit 2
with the same message within seconds and leave nothing behind.
"""

from __future__ import annotations

import os
import re
import struct
import subprocess
import sys
import zlib
from pathlib import Path

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from PIL import Image

from toolbox.scenario import Scenario, ScenarioError, load_scenario

GOOD = """\
name: tiny
random_seed: 3
train: 20
test: 10
slots: 3
objective: {kind: best_cost, normalizer: 2.0}
domain:
  kind: synthetic
  n_actions: 12
  n_groups: 4
methods:
  - {kind: conseqopt_regressor, name: ConSeqOpt}
  - {kind: static_greedy}
"""  # text added after it starts at line 14

MAPS = """\
name: maps
random_seed: 1
train: 8
test: 4
slots: 3
domain:
  kind: navigation
  map:
    kind: {kind}
    overhead_png: {overhead}
    {key}: {second}
{legend}methods:
  - {{kind: static_greedy}}
"""  # overhead_png's value is at 10:19, the class map's at 11:20, the cost map's at 11:19
LEGEND = """\
    legend:
      - {colour_rgb: [0, 255, 0], terrain: grass}
      - {colour_rgb: [0, 0, 255], terrain: water}
"""
GRASS, WATER = (0, 255, 0), (0, 0, 255)

BOMB = "a: &a [x, x, x, x, x, x, x, x, x]\n" + "".join(
    f"{chr(98 + i)}: &{chr(98 + i)} [{', '.join([f'*{chr(97 + i)}'] * 9)}]\n" for i in range(8))


def _text(tmp_path: Path, text: str | bytes) -> Path:
    path = tmp_path / "s.yaml"
    path.write_bytes(text if isinstance(text, bytes) else text.encode())
    return path


def _fifo(tmp_path: Path) -> Path:
    os.mkfifo(tmp_path / "s.yaml")
    return tmp_path / "s.yaml"


def _symlink_loop(tmp_path: Path) -> Path:
    (tmp_path / "s.yaml").symlink_to(tmp_path / "s.yaml")
    return tmp_path / "s.yaml"


def _png(path: Path, pixels) -> str:
    Image.fromarray(np.asarray(pixels, dtype=np.uint8)).save(path)
    return path.name


def _rgb(height: int, width: int, colour=GRASS) -> np.ndarray:
    return np.broadcast_to(np.asarray(colour, np.uint8), (height, width, 3))


def _bytes(path: Path, data: bytes) -> str:
    path.write_bytes(data)
    return path.name


def _png_header(path: Path, width: int, height: int) -> str:
    """A PNG of nothing but a header claiming width x height pixels."""
    def chunk(kind: bytes, data: bytes) -> bytes:
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))
    return _bytes(path, b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", width, height, 8, 2, 0, 0, 0))
                  + chunk(b"IEND", b""))


def _map_scenario(second_map, overhead=lambda p: _png(p, _rgb(32, 32, (90, 120, 60))), cost=False):
    """A navigation scenario whose class map (or cost map) is ``second_map(path)``."""
    def build(tmp_path: Path) -> Path:
        kind, key = ("cost_map_files", "cost_map_png") if cost else ("class_map_files", "class_map_png")
        names = {"overhead": overhead(tmp_path / "overhead.png"), "second": second_map(tmp_path / "map.png")}
        return _text(tmp_path, MAPS.format(kind=kind, key=key, legend="" if cost else LEGEND, **names))
    return build


def _unknown_colour(path: Path) -> str:
    pixels = np.array(_rgb(32, 32))
    pixels[5, 7] = (1, 2, 3)
    return _png(path, pixels)


def _good_png_bytes() -> bytes:
    from io import BytesIO

    buffer = BytesIO()
    Image.fromarray(np.random.default_rng(0).integers(0, 255, (32, 32, 3), dtype=np.uint8)).save(buffer, "PNG")
    return buffer.getvalue()


def _map_dir(path: Path) -> str:
    path.mkdir()
    return path.name


ALLOWED = "unknown key; allowed keys: name, description, random_seed, .*"
CLASS_MAP, OVERHEAD, COST_MAP = "11:20: domain.map.class_map_png: ", "10:19: domain.map.overhead_png: ", \
    "11:19: domain.map.cost_map_png: "
# (id, build(tmp_path) -> file, the first line after "FILE:" as a regex, number of lines)
CASES = [
    ("alias-bomb", lambda t: _text(t, GOOD + BOMB), r"14:\d+: f(\.\d+)+: more than 100000 values once aliases are expanded", 1),
    ("fifo", _fifo, r"1:1: cannot read scenario file: it is a FIFO, not a regular file", 1),
    ("dev-zero", lambda t: Path("/dev/zero"), r"1:1: cannot read scenario file: it is a character device, not a regular file", 1),
    ("symlink-loop", _symlink_loop, r"1:1: cannot read scenario file \(Too many levels of symbolic links\)", 1),
    ("directory", lambda t: t, r"1:1: cannot read scenario file: it is a directory, not a regular file", 1),
    ("file-over-1MiB", lambda t: _text(t, GOOD + "#" * (2 << 20) + "\n"), r"1:1: scenario file is larger than 1048576 bytes \(1 MiB\).*", 1),
    ("not-utf8", lambda t: _text(t, GOOD.encode() + b"x: \xff\n"), r"14:4: not UTF-8 text \(byte 0xff\)", 1),
    ("deep-flow", lambda t: _text(t, GOOD + "description: " + "[" * 100_000 + "\n"), r"14:78: description(\.0){63}: nested deeper than 64 levels", 1),
    ("deep-block", lambda t: _text(t, GOOD + "".join("  " * i + f"k{i}:\n" for i in range(100))), r"78:129: k0(\.k\d+){63}: nested deeper than 64 levels", 1),
    ("deep-aliases", lambda t: _text(t, GOOD + "a: &a " + "[" * 40 + "]" * 40 + "\nb: &b " + "[" * 40 + "*a" + "]" * 40 + "\n"),
     r"14:\d+: b(\.0)+: nested deeper than 64 levels once aliases are expanded", 1),
    ("circular-alias", lambda t: _text(t, GOOD + "extra: &c [1, *c]\n"), r"14:8: extra\.1: circular alias: .*", 1),
    ("circular-mapping", lambda t: _text(t, GOOD + "extra: &c {a: {b: *c}}\n"), r"14:8: extra\.a\.b: circular alias: .*", 1),
    ("inf", lambda t: _text(t, GOOD.replace("normalizer: 2.0", "normalizer: .inf")), r"6:42: objective\.normalizer: must be finite; found inf", 1),
    ("1e400", lambda t: _text(t, GOOD.replace("normalizer: 2.0", "normalizer: 1e400")), r"6:42: objective\.normalizer: must be finite; found inf", 1),
    ("nan", lambda t: _text(t, GOOD.replace("normalizer: 2.0", "normalizer: .nan")), r"6:42: objective\.normalizer: must be finite; found nan", 1),
    ("minus-inf-in-domain", lambda t: _text(t, GOOD.replace("n_groups: 4", "n_groups: 4\n  penalty: -.inf")), r"11:12: domain\.penalty: must be finite; found -inf", 1),
    ("1MB-value", lambda t: _text(t, GOOD.replace("name: tiny", "name: " + "x" * 1_000_000)),
     r"1:7: name: String should have at most 80 characters; found 'x{78}…", 1),
    ("1MB-key", lambda t: _text(t, GOOD.replace("  n_groups: 4", "  n_groups: 4\n  ? " + "k" * 1_000_000 + "\n  : 1")),
     r"11:5: domain\.k{79}…: unknown key; allowed keys: .*", 1),
    ("nul-raw", lambda t: _text(t, GOOD.replace("name: tiny", "name: ti\x00ny")), r"1:9: character '\\x00' is not allowed in YAML .*", 1),
    ("nul-escaped", lambda t: _text(t, GOOD.replace("name: tiny", 'name: "ti\\0ny\\nx\\u2028"')),
     r"1:7: name: String should match pattern .*; found 'ti\\x00ny\\nx\\u2028'", 1),
    ("null-key", lambda t: _text(t, GOOD + "~: 1\n"), r"14:1: ~: " + ALLOWED, 1),
    ("int-key", lambda t: _text(t, GOOD + "1: 1\n"), r"14:1: 1: " + ALLOWED, 1),
    ("nested-null-key", lambda t: _text(t, GOOD.replace("  n_groups: 4", "  n_groups: 4\n  ~: 3")), r"11:3: domain\.~: unknown key; .*", 1),
    ("list-key", lambda t: _text(t, GOOD + "? [a, b]\n: 1\n"), r"14:3: a key must be a plain scalar; found a list", 1),
    ("mapping-key", lambda t: _text(t, GOOD.replace("  n_groups: 4", "  n_groups: 4\n  {a: 1}: 2")),
     r"11:3: domain: a key must be a plain scalar; found a mapping", 1),
    ("long-int", lambda t: _text(t, GOOD.replace("train: 20", "train: " + "9" * 5000)), r"3:8: train: number of 5000 characters is too long \(at most 100\)", 1),
    ("merge-key", lambda t: _text(t, GOOD + "base: &b {x: 1}\nother:\n  <<: *b\n"), r"16:3: other\.<<: the YAML merge key '<<' is not supported; .*", 1),
    ("python-tag", lambda t: _text(t, GOOD + "x: !!python/object/apply:os.system ['true']\n"), r"14:4: x: tag '.*python/object/apply:os\.system' is not supported; .*", 1),
    ("bad-date", lambda t: _text(t, GOOD + "x: 2024-13-45\n"), r"14:4: x: cannot read '2024-13-45': month must be in 1\.\.12", 1),
    ("two-problems", lambda t: _text(t, GOOD.replace("train: 20", "train: yes").replace("slots: 3", "slots: 0")),
     r"3:8: train: Input should be a valid integer; found True .*", 2),
    ("25-problems", lambda t: _text(t, GOOD + "".join(f"u{i}: 1\n" for i in range(25))), r"14:1: u0: " + ALLOWED, 20),
    # map files, checked as the scenario loads
    ("map-corrupt", _map_scenario(lambda p: _bytes(p, _good_png_bytes()[:60] + bytes(200))), CLASS_MAP + r"cannot read the (map )?image.*", 1),
    ("map-truncated", _map_scenario(lambda p: _bytes(p, _good_png_bytes()[:300])), CLASS_MAP + r"cannot read the map image \(image file is truncated.*\)", 1),
    ("map-not-an-image", _map_scenario(lambda p: _bytes(p, b"not a picture")), CLASS_MAP + r"cannot read the image: not a PNG image", 1),
    ("map-a-folder", _map_scenario(_map_dir), CLASS_MAP + r"not a regular file: .*", 1),
    ("map-header-bomb", _map_scenario(lambda p: _png_header(p, 100_000, 100_000)), CLASS_MAP + r"cannot read the image: Image size \(10000000000 pixels\).*", 1),
    ("map-too-large", _map_scenario(lambda p: _png_header(p, 4097, 32)), CLASS_MAP + r"map of 4097x32 pixels; each side must have 16 to 4096 pixels", 1),
    ("map-too-small", _map_scenario(lambda p: _png(p, _rgb(8, 8)), overhead=lambda p: _png(p, _rgb(8, 8))),
     OVERHEAD + r"map of 8x8 pixels; each side must have 16 to 4096 pixels", 1),
    ("map-sizes-differ", _map_scenario(lambda p: _png(p, _rgb(32, 40))), CLASS_MAP + r"size 40x32 does not match overhead_png \(32x32\)", 1),
    ("map-colour-not-in-legend", _map_scenario(_unknown_colour),
     CLASS_MAP + r"1 pixels have colours missing from the legend, first \(1, 2, 3\) at column 7, row 5; .*", 1),
    ("map-all-lethal", _map_scenario(lambda p: _png(p, _rgb(32, 32, WATER))), CLASS_MAP + r"every cell is lethal", 1),
    ("cost-map-all-lethal", _map_scenario(lambda p: _png(p, np.full((32, 32), 255)), cost=True), COST_MAP + r"every cell is lethal .*", 1),
    ("overhead-not-an-image", _map_scenario(lambda p: _png(p, _rgb(32, 32)), overhead=lambda p: _bytes(p, b"GIF89a")),
     OVERHEAD + r"cannot read the image: not a PNG image", 1),
]


@pytest.mark.parametrize("build, first, n_lines", [c[1:] for c in CASES], ids=[c[0] for c in CASES])
def test_hostile_file_is_one_located_error_and_run_leaves_nothing(tmp_path, build, first, n_lines):
    path = build(tmp_path)
    out = tmp_path / "out"
    cli = subprocess.run([sys.executable, "-m", "toolbox.run", str(path), "--out", str(out)],
                         capture_output=True, text=True, timeout=120, cwd=tmp_path)  # a hang guard
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    lines = info.value.problems
    assert len(lines) == n_lines, str(info.value)
    for line in lines:
        assert re.match(re.escape(f"{path}:") + r"\d+:\d+: \S", line), line
        assert len(line) < len(str(path)) + 500
    assert re.fullmatch(first, lines[0][len(str(path)) + 1:]), lines[0]
    if n_lines == 20:
        assert lines[-1].endswith("(+5 more problems)")
    assert (cli.returncode, cli.stdout, cli.stderr) == (2, "", str(info.value) + "\n")
    assert not out.exists() and not (tmp_path / "reports").exists()


def test_a_good_map_pair_still_loads(tmp_path):
    path = _map_scenario(lambda p: _png(p, _rgb(32, 32)))(tmp_path)
    assert load_scenario(path).domain.map.class_map_png == str(tmp_path / "map.png")
    path = _map_scenario(lambda p: _png(p, np.full((32, 32), 10)), cost=True)(tmp_path)
    assert load_scenario(path).domain.map.kind == "cost_map_files"


def test_anchors_and_exponent_floats_are_plain_yaml(tmp_path):
    text = GOOD.replace("normalizer: 2.0", "normalizer: 2e-1") + "evaluation: &e {workers: 2}\n"
    scenario = load_scenario(_text(tmp_path, text.replace("{kind: static_greedy}", "{kind: static_greedy, name: &n sg}")))
    assert scenario.objective.normalizer == 0.2 and scenario.evaluation.workers == 2


# --- random YAML trees merged into a valid scenario: only ScenarioError may escape ------------
WEIRD = ["", "~", "<<", "*a", "&a", "!!python/object:os.system", "\x00", "\t", "\u2028", "\ufeff", "yes",
         "1e400", "-.inf", ".nan", "0x" + "f" * 120, "9" * 5000, "x" * 3000, "kind", "synthetic",
         "best_cost", "static_greedy", "2024-13-45", "1:20:30", "null", "\\", "'", '"', "{", "- ", "é≠😀"]
FIELDS = ["name", "description", "random_seed", "train", "test", "slots", "objective", "domain",
          "methods", "evaluation", "report", "kind", "n_actions", "normalizer", "estimator", "workers"]
SCALARS = st.one_of(st.none(), st.booleans(), st.integers(), st.floats(), st.text(max_size=12),
                    st.sampled_from(WEIRD))
KEYS = st.one_of(st.sampled_from(FIELDS), st.text(max_size=8), st.integers(-3, 3), st.none(),
                 st.booleans(), st.sampled_from(WEIRD))
TREES = st.recursive(SCALARS, lambda inner: st.one_of(st.lists(inner, max_size=4),
                                                      st.dictionaries(KEYS, inner, max_size=4)), max_leaves=24)
TARGETS = [(), ("domain",), ("objective",), ("methods", 0), ("methods", 1), ("evaluation",), ("report",)]


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(st.sampled_from(TARGETS), KEYS, TREES, st.booleans())
def test_random_trees_give_a_scenario_or_located_lines(tmp_path, target, key, tree, unicode):
    data = yaml.safe_load(GOOD)
    section = data
    for part in target:
        section = section.setdefault(part, {}) if isinstance(part, str) else section[part]
    section[key] = tree
    path = tmp_path / "tree.yaml"
    path.write_text(yaml.safe_dump(data, allow_unicode=unicode), encoding="utf-8")
    try:
        assert isinstance(load_scenario(path), Scenario)
    except ScenarioError as exc:
        for line in exc.problems:
            assert re.match(re.escape(f"{path}:") + r"\d+:\d+: ", line), line
