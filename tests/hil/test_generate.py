"""Demo generation: any demo count, classifier examples consistent with it, atomic output, clear reruns."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

import share_rl_envs  # noqa: F401
from share_rl_envs.hil import generate as gen
from share_rl_envs.hil.datasets import load_transitions
from share_rl_envs.hil.generate import check_counts, dataset_id_for, generate, load_classifier_examples, main

ENV_ID = "ShareRL/HanDD-AMP-v1"
DATASET_ID = dataset_id_for(ENV_ID)


def _everything_under(folder: Path) -> list[str]:
    return sorted(str(p.relative_to(folder)) for p in folder.rglob("*")) if folder.exists() else []


@pytest.mark.parametrize("demos", [1, 3])
def test_any_demo_count_works_and_the_examples_follow_it(tmp_path, demos) -> None:
    summary = generate(tmp_path, ENV_ID, demos=demos, seed=0)
    assert summary["demos"] == demos and summary["classifier_examples"] == 2 * demos
    examples = load_classifier_examples(tmp_path / "classifier_examples.npz", env_id=ENV_ID)
    assert list(examples["label"]) == [1] * demos + [0] * demos
    assert len(np.unique(load_transitions(DATASET_ID, tmp_path).episode_ids)) == demos
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")], "the staging folder is removed"


def test_default_examples_cap_at_twenty() -> None:
    assert check_counts(5) == (5, 5)
    assert check_counts(40) == (40, 20)
    assert check_counts(40, 30) == (40, 30)


@pytest.mark.parametrize("demos, examples, match", [(0, None, "demos must be an integer >= 1"),
                                                     (2, 0, "examples must be an integer >= 1"),
                                                     (True, None, "demos must be an integer"),
                                                     (2, 3, r"--examples 2 or fewer .* or --demos 3")])
def test_bad_counts_fail_before_any_work(tmp_path, demos, examples, match) -> None:
    out = tmp_path / "out"
    with pytest.raises(ValueError, match=match):
        generate(out, ENV_ID, demos=demos, examples=examples)
    assert not out.exists()


@pytest.mark.parametrize("fault", [RuntimeError("disk full"), KeyboardInterrupt()])
@pytest.mark.parametrize("where", ["classifier_examples", "move_dataset"])
def test_a_failure_leaves_no_partial_output(tmp_path, monkeypatch, fault, where) -> None:
    original = getattr(gen, where)

    def fail(*args, **kwargs):
        if where == "move_dataset":  # fail mid-commit: the examples and summary are already in place
            assert (tmp_path / "classifier_examples.npz").is_file()
        raise fault

    monkeypatch.setattr(gen, where, fail)
    with pytest.raises(type(fault)):
        generate(tmp_path, ENV_ID, demos=1)
    assert _everything_under(tmp_path) == []
    monkeypatch.setattr(gen, where, original)
    assert generate(tmp_path, ENV_ID, demos=1)["demos"] == 1, "a rerun works: nothing was left behind"


def test_a_rerun_needs_overwrite_and_overwrite_replaces_everything(tmp_path) -> None:
    generate(tmp_path, ENV_ID, demos=1)
    before = _everything_under(tmp_path)
    with pytest.raises(FileExistsError, match="--overwrite"):
        generate(tmp_path, ENV_ID, demos=2)
    assert _everything_under(tmp_path) == before
    summary = generate(tmp_path, ENV_ID, demos=2, overwrite=True)
    assert json.loads((tmp_path / "summary.json").read_text()) == summary
    assert len(np.unique(load_transitions(DATASET_ID, tmp_path).episode_ids)) == 2
    assert list(load_classifier_examples(tmp_path / "classifier_examples.npz")["label"]) == [1, 1, 0, 0]
    assert _everything_under(tmp_path) == before, "same files, none left over"


def test_cli_says_how_to_load_with_minari_and_how_to_rerun(tmp_path, capsys) -> None:
    with pytest.raises(SystemExit):
        main(["--help"])
    assert "MINARI_DATASETS_PATH=" in capsys.readouterr().out
    main(["--out", str(tmp_path), "--demos", "1"])
    last = capsys.readouterr().out.strip().splitlines()[-1]
    assert last == f"load with minari: MINARI_DATASETS_PATH={tmp_path.resolve()} minari show {DATASET_ID}"
    with pytest.raises(SystemExit) as stop:
        main(["--out", str(tmp_path), "--demos", "1"])
    assert stop.value.code == 2 and "--overwrite" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["--out", str(tmp_path), "--demos", "0"])
    assert "--demos: must be an integer >= 1" in capsys.readouterr().err


def test_plain_minari_api_and_cli_load_the_demos_with_the_env_var(tmp_path, monkeypatch) -> None:
    import minari

    generate(tmp_path, ENV_ID, demos=2)
    monkeypatch.setenv("MINARI_DATASETS_PATH", str(tmp_path))
    dataset = minari.load_dataset(DATASET_ID)
    assert dataset.total_episodes == 2
    assert dataset.spec.env_spec.id == ENV_ID
    cli = Path(sys.executable).parent / "minari"
    if cli.is_file():
        shown = subprocess.run([str(cli), "show", DATASET_ID], capture_output=True, text=True, timeout=120,
                               env={**os.environ, "COLUMNS": "200"})
        assert shown.returncode == 0, shown.stderr
        assert DATASET_ID in shown.stdout and "Total Episodes" in shown.stdout


def test_ctrl_c_during_the_cli_leaves_nothing(tmp_path) -> None:
    # A shell starts background jobs with SIGINT ignored, and the child would inherit that (Python then
    # installs no KeyboardInterrupt handler): give it the default disposition, as a terminal's Ctrl-C sees.
    run = subprocess.Popen([sys.executable, "-m", "share_rl_envs.hil.generate", "--out", str(tmp_path),
                            "--demos", "200"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                           env={**os.environ, "OMP_NUM_THREADS": "1"},
                           preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    try:
        deadline = time.monotonic() + 120
        while not list(tmp_path.glob(".staging-*")) and time.monotonic() < deadline and run.poll() is None:
            time.sleep(0.1)
        time.sleep(1.0)  # into the demo collection
        run.send_signal(signal.SIGINT)
        _, err = run.communicate(timeout=120)
    finally:
        if run.poll() is None:
            run.kill()
    assert run.returncode == 130, err
    assert "interrupted: nothing was written" in err
    assert _everything_under(tmp_path) == []


def test_leftovers_without_a_dataset_are_replaced_and_a_dataset_written_meanwhile_is_kept(tmp_path, monkeypatch):
    """The dataset is committed last: examples without it are leftovers of a killed run, not a dataset."""
    (tmp_path / "classifier_examples.npz").write_bytes(b"left over")
    summary = generate(tmp_path, demos=1)
    assert summary["demos"] == 1 and load_classifier_examples(tmp_path / "classifier_examples.npz")["label"].size
    import share_rl_envs.hil.generate as gen

    real_collect = gen.collect_demos

    def collect_then_another_process_commits(*args, **kwargs):
        result = real_collect(*args, **kwargs)
        (tmp_path / "other" / dataset_id_for("ShareRL/HanDD-AMP-v1")).mkdir(parents=True)
        return result

    monkeypatch.setattr(gen, "collect_demos", collect_then_another_process_commits)
    with pytest.raises(FileExistsError, match="another process wrote it"):
        generate(tmp_path / "other", demos=1)
