"""Hostile model bundles, each built from a real bundle with skops' own format.

Shared by ``tests/test_bundle_security.py`` (which pins each refusal) and
``benchmarks/hostile_bundles.py`` (which times them). :func:`write_runs` runs two tiny
synthetic scenarios that between them save a model of every method kind and estimator kind
the toolbox writes; every case of :data:`CASES` copies one method of such a bundle into a
folder of its own, tampers with it and fixes the manifest's checksum, so that only the
tampering itself stands between the file and the estimator.
"""

from __future__ import annotations

import hashlib
import io
import itertools
import json
import os
import shutil
import struct
import zipfile
import zlib
from pathlib import Path

import numpy as np

KINDS_SCENARIO = """\
name: every_kind
random_seed: 3
train: 30
test: 6
slots: 3
new_actions: 2
domain: {kind: synthetic, n_actions: 8, n_groups: 3}
methods:
  - {kind: conseqopt_classifier, name: classifier ridge}
  - {kind: conseqopt_classifier, name: classifier trees, estimator: {kind: regression, regressor: {kind: extra_trees, n_estimators: 2}}}
  - {kind: conseqopt_classifier, name: classifier boosting, estimator: {kind: regression, regressor: {kind: gradient_boosting, max_iter: 2}}}
  - {kind: conseqopt_classifier, name: classifier svm, estimator: {kind: slack_svm, n_epochs: 1}}
  - {kind: conseqopt_regressor, name: regressor ridge, predict_with_new_actions: true}
  - {kind: conseqopt_regressor, name: regressor trees, estimator: {kind: extra_trees, n_estimators: 2}, difference: signed, aggregate: min}
  - {kind: conseqopt_regressor, name: regressor boosting, estimator: {kind: gradient_boosting, max_iter: 2}, max_train_actions: 3}
  - {kind: conseqopt_regressor, name: regressor deep trees, estimator: {kind: extra_trees, n_estimators: 2, min_samples_leaf: 1}}
  - {kind: scp, name: scp ridge, n_rounds: 1}
  - {kind: scp, name: scp trees, n_rounds: 1, estimator: {kind: extra_trees, n_estimators: 2}}
  - {kind: scp, name: scp boosting, n_rounds: 1, estimator: {kind: gradient_boosting, max_iter: 2}, max_train_actions: 3}
  - {kind: sort_first_slot, name: sort ridge}
  - {kind: sort_first_slot, name: sort trees, estimator: {kind: extra_trees, n_estimators: 2}}
  - {kind: sort_first_slot, name: sort boosting, estimator: {kind: gradient_boosting, max_iter: 2}}
  - {kind: static_greedy}
  - {kind: success_rate}
  - {kind: random_order}
  - {kind: cross_validated, folds: 2, candidates: [{kind: static_greedy}, {kind: conseqopt_regressor}]}
  - {kind: reference, action: first_action}
  - {kind: oracle}
report: {recordings: 0, bootstrap_resamples: 100}
"""
SUCCESS_SCENARIO = """\
name: every_kind_success
random_seed: 3
train: 30
test: 6
slots: 3
objective: {kind: probability_of_success}
domain: {kind: synthetic, n_actions: 8, n_groups: 3}
methods:
  - {kind: conseqopt_classifier, name: classifier ridge}
  - {kind: conseqopt_regressor, name: regressor ridge}
  - {kind: scp, name: scp trees, n_rounds: 1, estimator: {kind: extra_trees, n_estimators: 2}}
  - {kind: static_greedy}
report: {recordings: 0, bootstrap_resamples: 100}
"""
MiB = 1 << 20
_ids = itertools.count(10**15)


def write_runs(folder: Path) -> list[tuple[dict, Path]]:
    """The results and model folder of a run of each scenario above."""
    from toolbox import pipeline
    from toolbox.scenario import load_scenario

    runs = []
    for name, text in (("kinds", KINDS_SCENARIO), ("success", SUCCESS_SCENARIO)):
        (folder / f"{name}.yaml").write_text(text)
        results = pipeline.run(load_scenario(folder / f"{name}.yaml"), folder / name, workers=1)
        runs.append((results, folder / name / "model"))
    return runs


def skops_pairs(data: bytes) -> set[tuple[str, str]]:
    """Every (loader, qualified name) of a ``.skops`` file's schema, scanned as plain JSON."""
    with zipfile.ZipFile(io.BytesIO(data)) as archive:
        stack, pairs = [json.loads(archive.read("schema.json"))], set()
    while stack:
        item = stack.pop()
        if isinstance(item, dict):
            if "__loader__" in item:
                name = f"{item['__module__']}.{item['__class__']}"
                if item["__loader__"] == "MethodNode":
                    name += "." + item["content"]["func"]
                pairs.add((item["__loader__"], name))
            stack.extend(item.values())
        elif isinstance(item, list):
            stack.extend(item)
    return pairs


# -- skops nodes ------------------------------------------------------------------------------
def node(loader: str, qualified: str, **keys) -> dict:
    module, _, cls = qualified.rpartition(".")
    return {"__class__": cls, "__module__": module, "__loader__": loader, "__id__": next(_ids), **keys}


def json_node(value) -> dict:
    return node("JsonNode", "builtins.str", content=json.dumps(value), is_json=True)


def list_node(items: list, loader: str = "ListNode", qualified: str = "builtins.list") -> dict:
    return node(loader, qualified, content=items)


def tuple_node(items: list) -> dict:
    return list_node(items, "TupleNode", "builtins.tuple")


def dict_node(content: dict) -> dict:
    return node("DictNode", "builtins.dict", content=content,
                key_types=list_node([node("TypeNode", "builtins.str") for _ in content]))


def call_node(qualified: str, *args, loader: str = "ConstructorFromReduceNode") -> dict:
    """A node that calls ``qualified(*args)`` when skops builds it."""
    return node(loader, qualified, content=tuple_node([json_node(a) if not isinstance(a, dict) else a
                                                        for a in args]))


# -- bundle files -----------------------------------------------------------------------------
def sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def copy_method(model: Path, target: Path, method: str) -> tuple[Path, dict]:
    """``target``: the manifest of ``model`` and the file of one of its methods."""
    target.mkdir(parents=True, exist_ok=True)
    manifest = json.loads((model / "manifest.json").read_text())
    entry = next(m for m in manifest["methods"] if m["name"] == method)
    shutil.copy(model / "manifest.json", target / "manifest.json")
    shutil.copy(model / entry["file"], target / entry["file"])
    return target / entry["file"], manifest


def edit_manifest(folder: Path, edit) -> None:
    manifest = json.loads((folder / "manifest.json").read_text())
    edit(manifest)
    (folder / "manifest.json").write_text(json.dumps(manifest))


def refix(path: Path) -> None:
    """The manifest's checksum of ``path`` set to what ``path`` now holds."""
    edit_manifest(path.parent, lambda m: m["files"].__setitem__(path.name, sha256(path)))


def read_members(path: Path) -> dict[str, bytes]:
    with zipfile.ZipFile(path) as archive:
        return {name: archive.read(name) for name in archive.namelist()}


def write_members(path: Path, members: dict[str, bytes]) -> None:
    with zipfile.ZipFile(path, "w") as archive:
        for name, data in members.items():
            archive.writestr(name, data)
    refix(path)


def edit_schema(path: Path, edit) -> None:
    """Rewrite ``path`` with ``edit(schema)`` applied, its arrays kept, checksum fixed."""
    members = read_members(path)
    schema = json.loads(members["schema.json"])
    edit(schema)
    members["schema.json"] = json.dumps(schema).encode()
    write_members(path, members)


def add_attribute(path: Path, key: str, value: dict) -> None:
    """The root object of ``path`` gets the attribute ``key`` holding the node ``value``."""
    def edit(schema):
        attrs = schema["content"]
        attrs["content"][key] = value
        attrs["key_types"]["content"].append(node("TypeNode", "builtins.str"))
    edit_schema(path, edit)


def find(schema, test) -> list[dict]:
    """The nodes of ``schema`` for which ``test(node)`` holds."""
    stack, found = [schema], []
    while stack:
        item = stack.pop()
        if isinstance(item, dict):
            if "__loader__" in item and test(item):
                found.append(item)
            stack.extend(item.values())
        elif isinstance(item, list):
            stack.extend(item)
    return found


def raw_zip(entries: list[tuple[str, bytes, int, int, int]]) -> bytes:
    """A zip of ``(name, payload, method, crc, size)`` entries written as given (no checks)."""
    body, central = bytearray(), bytearray()
    for name, payload, method, crc, size in entries:
        offset, encoded = len(body), name.encode()
        body += struct.pack("<4s5H3L2H", b"PK\x03\x04", 20, 0, method, 0, 0, crc, len(payload), size,
                            len(encoded), 0) + encoded + payload
        central += struct.pack("<4s6H3L5H2L", b"PK\x01\x02", 20, 20, 0, method, 0, 0, crc, len(payload),
                               size, len(encoded), 0, 0, 0, 0, 0, offset) + encoded
    end = struct.pack("<4s4H2LH", b"PK\x05\x06", 0, 0, len(entries), len(entries), len(central), len(body), 0)
    return bytes(body + central + end)


def stored(name: str, data: bytes) -> tuple[str, bytes, int, int, int]:
    return name, data, zipfile.ZIP_STORED, zlib.crc32(data), len(data)


def deflate_bomb(size: int) -> bytes:
    """A raw deflate stream of ``size`` zero bytes (whole MiB), about a thousand times smaller:
    one compressed MiB with a full flush (it reads nothing before it) repeated, then a final
    empty block."""
    compressor = zlib.compressobj(9, zlib.DEFLATED, -15)
    part = compressor.compress(bytes(MiB)) + compressor.flush(zlib.Z_FULL_FLUSH)
    return part * (size // MiB) + b"\x03\x00"


def replace_file(path: Path, data: bytes) -> None:
    path.write_bytes(data)
    refix(path)


# -- the cases --------------------------------------------------------------------------------
def _attribute(value):
    return lambda path, marker: add_attribute(path, "payload", value(marker))


def _pickled_object_array(marker: Path) -> bytes:
    """An object array whose pickle would run ``touch marker`` if numpy loaded it with pickle."""
    class Payload:
        def __reduce__(self):
            return os.system, (f"touch {marker}",)

    buffer = io.BytesIO()
    np.save(buffer, np.array([Payload()], dtype=object), allow_pickle=True)
    return buffer.getvalue()


def _object_npy(path: Path, marker: Path) -> None:
    members = read_members(path)
    array = node("NdArrayNode", "numpy.ndarray", type="numpy")
    array["file"] = f"{array['__id__']}.npy"
    members[array["file"]] = _pickled_object_array(marker)
    schema = json.loads(members["schema.json"])
    schema["content"]["content"]["payload"] = array
    schema["content"]["key_types"]["content"].append(node("TypeNode", "builtins.str"))
    members["schema.json"] = json.dumps(schema).encode()
    write_members(path, members)


def _zip_of(entries):
    return lambda path, marker: replace_file(path, raw_zip(entries(path)))


def _schema_and(extra):
    """The file's own schema.json followed by the members ``extra(path)``."""
    return _zip_of(lambda path: [stored("schema.json", read_members(path)["schema.json"]), *extra(path)])


def _bomb(claimed: int | None, size: int = 1100 * MiB):
    stream = deflate_bomb(size)
    return _zip_of(lambda path: [("schema.json", stream, zipfile.ZIP_DEFLATED, 0,
                                  size if claimed is None else claimed)])


def _nested_lists(levels: int) -> dict:
    inner = json_node(0)
    for _ in range(levels):
        inner = list_node([inner])
    return inner


def _shared_id(path, marker):
    first, second = json_node(1), json_node(2)
    second["__id__"] = first["__id__"]
    add_attribute(path, "payload", list_node([first, second]))


def _deep_json(levels: int):
    return lambda path, marker: edit_schema(path, lambda s: s["content"]["content"].__setitem__(
        "n_slots", {**s["content"]["content"]["n_slots"], "content": json.loads("[" * levels + "]" * levels)}))


def _raw_schema(text: bytes):
    return lambda path, marker: write_members(path, {**read_members(path), "schema.json": text})


def _symlink(path: Path, marker: Path) -> None:
    outside = path.parent.parent / "outside.skops"
    path.rename(outside)
    path.symlink_to(outside)


def _tree_edit(test, edit):
    """Edit the node array of the first tree (a node ``test`` accepts) that has a split, and
    every copy of it (skops writes a forest again where a method of it is kept)."""
    def build(path, marker):
        members = read_members(path)
        for tree in find(json.loads(members["schema.json"]), test):
            data = members[tree["content"]["content"]["nodes"]["file"]]
            if len(np.load(io.BytesIO(data), allow_pickle=False)) > 1:
                break
        array = np.load(io.BytesIO(data), allow_pickle=False)
        edit(array)
        buffer = io.BytesIO()
        np.save(buffer, array, allow_pickle=False)
        for name in [name for name, value in members.items() if value == data]:
            members[name] = buffer.getvalue()
        write_members(path, members)
    return build


def _tree_outputs(path, marker):
    def edit(schema):
        trees = find(schema, lambda n: n["__loader__"] == "TreeNode")
        outputs = json_node(10**9)
        for tree in trees:
            if tree["__id__"] == trees[0]["__id__"]:
                tree["__reduce__"]["args"]["content"][2] = outputs
    edit_schema(path, edit)


def _is_tree(state) -> bool:
    return state["__loader__"] == "TreeNode"


def _is_predictor(state) -> bool:
    return state["__class__"] == "TreePredictor"


def _set(field: str, value, index=0):
    def edit(array):
        array[field][index] = value
    return edit


MANIFEST_CASES = {
    "versions_list": (lambda m: m.__setitem__("versions", [1, 2]),
                      "versions: expected an object of package names to version strings (or null), found [1, 2]"),
    "versions_without_scikit_learn": (lambda m: m["versions"].pop("scikit-learn"), "versions.scikit-learn: missing"),
    "methods_string": (lambda m: m.__setitem__("methods", "x"), "methods: expected a list of method entries, found 'x'"),
    "method_without_file": (lambda m: m["methods"][0].pop("file"), "methods[0]: expected an object of "
                            "['features', 'file', 'kind', 'n_fit', 'n_predict', 'name', 'refit', 'role', "
                            "'training_score'], found"),
    "n_fit_string": (lambda m: m["methods"][0].__setitem__("n_fit", "3"), "methods[0].n_fit: expected an integer, found '3'"),
    "n_predict_beyond_the_actions": (lambda m: m["methods"][0].__setitem__("n_predict", 10**6),
                                     "methods[0]: n_fit and n_predict must satisfy"),
    "unknown_kind": (lambda m: m["methods"][0].__setitem__("kind", "eval"), "methods[0].kind: 'eval' is not a kind a bundle saves"),
    "file_outside": (lambda m: m["files"].__setitem__("../x.skops", "0" * 64),
                     "files: '../x.skops' is not a plain .skops, data_ or refit.npz file name inside the bundle"),
    "file_absolute": (lambda m: m["files"].__setitem__("/etc/passwd", "0" * 64),
                      "files: '/etc/passwd' is not a plain .skops, data_ or refit.npz file name inside the bundle"),
    "digest_not_hex": (lambda m: m["files"].__setitem__("static_greedy.skops", "abc"),
                       "files.static_greedy.skops: expected 64 lowercase hex digits, found 'abc'"),
    "action_ids_numbers": (lambda m: m.__setitem__("action_ids", [1, 2]), "action_ids: expected a list of strings, found [1, 2]"),
    "slots_string": (lambda m: m.__setitem__("slots", "3"), "slots: expected a positive integer, found '3'"),
    "slots_bool": (lambda m: m.__setitem__("slots", True), "slots: expected a positive integer, found True"),
    "objective_list": (lambda m: m.__setitem__("objective", []), "objective: expected {kind: string, normalizer: number or null}, found []"),
    "files_missing": (lambda m: m.pop("files"), "files: missing"),
    "unknown_field": (lambda m: m.__setitem__("hook", "x"), "hook: not a field of a bundle manifest"),
    "schema_string": (lambda m: m.__setitem__("schema", "1"), "not a bundle manifest of schema 1 or 2"),
    "refit_seed_string": (lambda m: m["methods"][0]["refit"].__setitem__("random_state", "3"),
                          "methods[0].refit.random_state: expected an integer in [0, 2**32), found '3'"),
    "refit_array_outside": (lambda m: m["methods"][0]["refit"].__setitem__("inputs", "../a0"),
                            "methods[0].refit.inputs: expected an array name a<number>, found '../a0'"),
    "refit_other_file": (lambda m: m["methods"][0]["refit"].__setitem__("file", "x.skops"),
                         "methods[0].refit.file: expected 'refit.npz' listed in files, found 'x.skops'"),
    "refit_list": (lambda m: m["methods"][0].__setitem__("refit", []),
                   "methods[0].refit: expected null or an object of"),
    "training_score_string": (lambda m: m["methods"][0].__setitem__("training_score", "1"),
                              "methods[0].training_score: expected a finite number or null, found '1'"),
    "default_method_unknown": (lambda m: m.__setitem__("default_method", "eval"),
                               "default_method: 'eval' names no method of the bundle"),
    "default_method_missing": (lambda m: m.pop("default_method"), "default_method: missing"),
    "deep": (lambda m: m.__setitem__("scenario", json.loads('{"a":' * 100 + "1" + "}" * 100)),
             "not a bundle manifest (nested deeper than 64 levels)"),
}
"""A manifest edit and the end of the message it gets."""

SKOPS_CASES = {
    # code a prefix allow-list of sklearn.* would have run
    "reduce_check_output": (_attribute(lambda m: call_node("sklearn.utils._testing.check_output", ["touch", str(m)])),
                            "holds types outside the allow-list: ['sklearn.utils._testing.check_output']"),
    "loss_check_output": (_attribute(lambda m: node("LossNode", "sklearn.utils._testing.check_output",
                                                    __reduce__={"args": tuple_node([json_node(["touch", str(m)])])},
                                                    content=dict_node({}))),
                          "holds types outside the allow-list: ['sklearn.utils._testing.check_output']"),
    "object_check_output": (_attribute(lambda m: node("ObjectNode", "sklearn.utils._testing.check_output", content=dict_node({}))),
                            "holds types outside the allow-list: ['sklearn.utils._testing.check_output']"),
    "function_check_output": (_attribute(lambda m: node("FunctionNode", "sklearn.utils._testing.check_output")),
                              "holds types outside the allow-list: ['sklearn.utils._testing.check_output']"),
    "run_python_script": (_attribute(lambda m: call_node("sklearn.utils._testing.assert_run_python_script_without_output",
                                                         f"open({str(m)!r}, 'w')")),
                          "holds types outside the allow-list: "
                          "['sklearn.utils._testing.assert_run_python_script_without_output']"),
    "eval": (_attribute(lambda m: call_node("builtins.eval", f"__import__('os').system('touch {m}')")),
             "holds types outside the allow-list: ['builtins.eval']"),
    "os_system": (_attribute(lambda m: call_node("os.system", f"touch {m}")), "holds types outside the allow-list: ['os.system']"),
    "os_system_function": (_attribute(lambda m: node("FunctionNode", "os.system")), "holds types outside the allow-list: ['os.system']"),
    "partial": (_attribute(lambda m: node("PartialNode", "functools.partial", content={
        "func": node("FunctionNode", "os.system"), "args": tuple_node([json_node(f"touch {m}")]),
        "kwds": dict_node({}), "namespace": json_node(None)})),
                "holds types outside the allow-list: ['functools.partial']"),
    "operator": (_attribute(lambda m: node("OperatorFuncNode", "operator.methodcaller",
                                           attrs=tuple_node([json_node("system"), json_node(f"touch {m}")]))),
                 "holds types outside the allow-list: ['operator.methodcaller']"),
    "type_import": (_attribute(lambda m: node("TypeNode", "os.system")), "holds types outside the allow-list: ['os.system']"),
    "method_fit": (_attribute(lambda m: node("MethodNode", "toolbox.conseqopt.baselines.StaticGreedy",
                                             content={"func": "fit", "obj": dict_node({})})),
                   "holds types outside the allow-list: ['toolbox.conseqopt.baselines.StaticGreedy.fit']"),
    "allowed_class_as_reduce": (_attribute(lambda m: call_node("sklearn.linear_model._ridge.Ridge", 1.0)),
                                "holds types outside the allow-list: "
                                "['sklearn.linear_model._ridge.Ridge as ConstructorFromReduceNode']"),
    "unknown_loader": (_attribute(lambda m: node("EvilNode", "builtins.dict", content={})),
                       "holds types outside the allow-list: ['builtins.dict as EvilNode']"),
    "hides_a_method": (lambda path, marker: add_attribute(path, "predict", json_node(1)),
                       "sets the attribute 'predict', which would hide what its class defines"),
    "shared_id": (_shared_id, "schema.json: two different nodes share the __id__"),
    "protocol_0": (lambda path, marker: edit_schema(path, lambda s: s.__setitem__("protocol", 0)),
                   "schema.json: protocol '0'; this toolbox reads skops protocol 2"),
    "deep_nodes": (_attribute(lambda m: _nested_lists(70)), "schema.json: nodes nested deeper than 64 levels"),
    "deep_json": (_deep_json(300), "schema.json: a JSON node's content is not a JSON text of at most 1048576 characters"),
    "deeper_than_python": (_raw_schema(b"[" * 100_000 + b"]" * 100_000),
                           "schema.json is not JSON (maximum recursion depth exceeded"),
    "too_many_nodes": (_attribute(lambda m: list_node([json_node(0)] * 100_001)), "schema.json: more than 100000 nodes"),
    "json_array_node": (_attribute(lambda m: node("NdArrayNode", "numpy.ndarray", type="json", content=[], shape=json_node(1))),
                        "has the keys"),
    "object_npy": (_object_npy, "holds an array of dtype object; a bundle's arrays are numbers (no objects, which would need pickle)"),
    "random_bytes": (lambda path, marker: replace_file(path, np.random.default_rng(0).bytes(4096)),
                     "not a skops file (no zip end record at its end)"),
    "member_outside": (_schema_and(lambda path: [stored("../evil.npy", b"x")]),
                       "holds a member named '../evil.npy'; a skops file holds only schema.json and <number>.npy"),
    "member_absolute": (_schema_and(lambda path: [stored("/tmp/evil.npy", b"x")]),
                        "holds a member named '/tmp/evil.npy'"),
    "member_twice": (_schema_and(lambda path: [stored("schema.json", b"{}")]), "holds the member schema.json more than once"),
    "too_many_members": (_schema_and(lambda path: [stored(f"{i}.npy", b"") for i in range(1, 20_001)]),
                         "has 20001 zip members in a"),
    "schema_bomb": (_bomb(None), "member schema.json unpacks to more than 33554432 bytes"),
    "schema_bomb_lying_header": (_bomb(1000), "not a skops file (corrupt zip: Bad CRC-32 for file 'schema.json')"),
    "symlink_outside": (_symlink, "is a symbolic link; a bundle's files must be regular files inside it"),
    "fifo": (lambda path, marker: (path.unlink(), os.mkfifo(path)), "is a FIFO, not a regular file"),
}
"""A tampering of the static-greedy bundle's ``.skops`` file and the end of its message."""

TREE_CASES = {
    "tree_outputs": ("regressor trees", _tree_outputs,
                     "a tree's n_features is not in [1, 16777216] or its n_outputs not in [1, 1048576]"),
    "tree_cycle": ("regressor trees", _tree_edit(_is_tree, lambda a: (_set("left_child", 0)(a), _set("right_child", 0)(a))),
                   "a tree has a split whose children are not later nodes of the tree"),
    "tree_feature": ("regressor trees", _tree_edit(_is_tree, _set("feature", 10**8)),
                     "a tree splits on a feature it does not have"),
    "boosting_feature": ("regressor boosting", _tree_edit(_is_predictor, _set("feature_idx", 10**8)),
                         "a gradient-boosting tree splits on a feature the model does not have"),
}
"""A tampering of a forest's or a boosting model's trees (method, edit, end of message)."""


# -- hostile refit data (refit.npz), loaded for a method shipped without its .skops file -------
def copy_refit(model: Path, target: Path, method: str) -> tuple[Path, dict]:
    """``target``: the manifest and ``refit.npz`` of ``model`` (no ``.skops`` file); the path of
    ``refit.npz`` and the method's entry."""
    target.mkdir(parents=True, exist_ok=True)
    shutil.copy(model / "manifest.json", target / "manifest.json")
    shutil.copy(model / "refit.npz", target / "refit.npz")
    manifest = json.loads((model / "manifest.json").read_text())
    return target / "refit.npz", next(m for m in manifest["methods"] if m["name"] == method)


def refit_members(path: Path) -> dict[str, np.ndarray]:
    with np.load(path, allow_pickle=False) as loaded:
        return {name: loaded[name] for name in loaded.files}


def _refit_array(field: str, value):
    """``refit.npz`` with the method's array ``field`` replaced by ``value(old array)``."""
    from toolbox.bundle.arrays import write_arrays

    def build(path: Path, entry: dict, marker: Path) -> None:
        arrays = refit_members(path)
        arrays[entry["refit"][field]] = value(arrays[entry["refit"][field]])
        replace_file(path, write_arrays(arrays))
    return build


def _refit_member(name: str, data):
    """``refit.npz`` with one more member ``name`` holding ``data(marker)``."""
    def build(path: Path, entry: dict, marker: Path) -> None:
        members = read_members(path)
        replace_file(path, raw_zip([*(stored(n, d) for n, d in members.items()), stored(name, data(marker))]))
    return build


def _npy_claiming(shape) -> bytes:
    header = {"descr": "<f8", "fortran_order": False, "shape": shape}
    buffer = io.BytesIO()
    np.lib.format.write_array_header_1_0(buffer, header)
    return buffer.getvalue()


def _refit_bomb(path: Path, entry: dict, marker: Path) -> None:
    """A member of 1000 MiB of zeros after a header claiming 3 numbers, deflated, whose zip entry
    claims 100 bytes (zipfile reads no more than that)."""
    compressor = zlib.compressobj(9, zlib.DEFLATED, -15)
    stream = compressor.compress(_npy_claiming((3,))) + compressor.flush(zlib.Z_FULL_FLUSH)
    replace_file(path, raw_zip([("a97.npy", stream + deflate_bomb(1000 * MiB), zipfile.ZIP_DEFLATED, 0, 100)]))


def _refit_sparse(path: Path, entry: dict, marker: Path) -> None:
    with open(path, "r+b") as handle:
        handle.truncate(30_000_000)  # sparse: no disk used


def _refit_symlink(path: Path, entry: dict, marker: Path) -> None:
    path.rename(marker.parent / "elsewhere.npz")
    path.symlink_to(marker.parent / "elsewhere.npz")


def _refit_spec(edit):
    def build(path: Path, entry: dict, marker: Path) -> None:
        def change(manifest):
            edit(next(m for m in manifest["methods"] if m["name"] == entry["name"])["refit"]["spec"])
        edit_manifest(path.parent, change)
    return build


def _swap_first_two(lists: np.ndarray) -> np.ndarray:
    lists = lists.copy()
    lists[0, [0, 1]] = lists[0, [1, 0]]
    return lists


REFIT_CASES = {
    "object_dtype": (_refit_member("a99.npy", _pickled_object_array),
                     "member a99.npy holds an array of dtype object; a bundle's arrays are numbers"),
    "inputs_of_objects_by_name": (_refit_array("inputs", lambda a: np.zeros(a.shape, dtype="U3")),
                                  "holds an array of dtype <U3; a bundle's arrays are numbers"),
    "outcomes_wrong_shape": (_refit_array("outcomes", lambda a: a[:, :-1]),
                             "outcomes: has the shape"),
    "inputs_one_dimensional": (_refit_array("inputs", lambda a: a.ravel()), "inputs: has the shape"),
    "verify_lists_floats": (_refit_array("verify_lists", lambda a: a.astype(float)),
                            "verify_lists: holds float64, expected integers"),
    "verify_lists_outside": (_refit_array("verify_lists", lambda a: a + 10**6),
                             "verify_lists: lists actions outside [0, "),
    "tampered_verification": (_refit_array("verify_lists", _swap_first_two),
                              "refitted on this installation, it lists other actions than the run did "
                              "for verification environment 0 (of "),
    "header_claims_a_terabyte": (_refit_member("a98.npy", lambda marker: _npy_claiming((10**11,))),
                                 "unpacks to more than 25000000 bytes"),
    "deflate_bomb_lying_header": (_refit_bomb, "not a refit file (corrupt zip: Bad CRC-32 for file 'a97.npy')"),
    "member_outside": (_refit_member("../a0.npy", lambda marker: b"x"),
                       "holds a member named '../a0.npy'; a refit file holds only a<number>.npy arrays"),
    "random_bytes": (lambda path, entry, marker: replace_file(path, os.urandom(4096)),
                     "not a refit file (no zip end record at its end)"),
    "oversized": (_refit_sparse, "is 30000000 bytes, more than the 25000000 a bundle's refit file may have"),
    "symlink": (_refit_symlink, "is a symbolic link"),
    "changed": (lambda path, entry, marker: path.write_bytes(path.read_bytes() + b"\0"), "checksum mismatch"),
    "spec_of_another_kind": (_refit_spec(lambda spec: spec.__setitem__("kind", "oracle")), "spec: kind 'oracle'"),
    "spec_unknown_kind": (_refit_spec(lambda spec: spec.__setitem__("kind", "eval")),
                          "spec: not a method the toolbox builds"),
}
"""A change to a bundle's refit data and the message its refit gets."""
