"""Runs of one problem set as an ablation: the settings that differ, read from the runs."""

from toolbox.report.ablation import changes, flat


def test_changed_settings_count_a_missing_field_as_its_default_and_a_file_by_its_name():
    parent = {"name": "a", "train": 140, "domain": {"optimizer": {"max_iterations": 40},
                                                    "seeds": {"library_file": "/tmp/one/lib.json"}}}
    child = {"name": "b", "train": 350, "domain": {"optimizer": {"max_iterations": 40, "edge_samples": 0},
                                                   "seeds": {"library_file": "/elsewhere/lib.json"},
                                                   "table": {"add_box": True}},
             "methods": [{"kind": "static_greedy"}]}
    defaults = flat({"domain": {"optimizer": {"edge_samples": 0}, "table": {"add_box": True}}})
    assert changes(parent, child, defaults) == ["train: 140 → 350"]
    child["domain"]["optimizer"]["edge_samples"] = 3
    assert changes(parent, child, defaults) == ["domain.optimizer.edge_samples: 0 → 3", "train: 140 → 350"]
