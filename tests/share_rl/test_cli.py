"""The share-rl command: every command answers --help under its own name; bad commands are named."""

from __future__ import annotations

import configparser
import sys
from pathlib import Path

import pytest

from share_rl import cli

ROOT = Path(__file__).resolve().parents[2]


def test_usage_lists_every_command(capsys) -> None:
    cli.main([])
    out = capsys.readouterr().out
    for name in cli.COMMANDS:
        assert f"  {name} " in out


@pytest.mark.parametrize("name", list(cli.COMMANDS))
def test_every_command_has_help(name, capsys, monkeypatch) -> None:
    monkeypatch.setattr(sys, "argv", list(sys.argv))  # cli.main rewrites argv[0] for argparse's prog
    with pytest.raises(SystemExit) as exit_:
        cli.main([name, "--help"])
    assert exit_.value.code == 0
    assert f"usage: share-rl {name}" in capsys.readouterr().out


def test_unknown_command_is_named(capsys) -> None:
    with pytest.raises(SystemExit) as exit_:
        cli.main(["trian"])
    assert exit_.value.code == 2
    assert "unknown command 'trian'" in capsys.readouterr().err


def test_list_prints_rows_profiles_and_env_ids(capsys, monkeypatch) -> None:
    import share_rl_envs
    from share_rl.harness.configs import PROFILES, ROWS

    monkeypatch.setattr(sys, "argv", list(sys.argv))
    cli.main(["list"])
    out = capsys.readouterr().out
    assert all(row in out for row in ROWS) and all(p in out for p in PROFILES)
    assert all(env_id in out for env_id in share_rl_envs.ENV_IDS)


def test_console_script_is_declared() -> None:
    config = configparser.ConfigParser()
    config.read(ROOT / "setup.cfg")
    assert "share-rl = share_rl.cli:main" in config["options.entry_points"]["console_scripts"]


def test_infer_net_writes_a_net_and_prints_a_one_line_summary(tmp_path, capsys, monkeypatch) -> None:
    from share_rl_envs.primitives import MPNet

    monkeypatch.setattr(sys, "argv", list(sys.argv))
    out = tmp_path / "net.yaml"
    cli.main(["infer-net", "--demos", "5", "--connector", "handd", "--out", str(out)])
    lines = capsys.readouterr().out.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("handd_inferred (5 demos): ")
    net = MPNet.from_yaml(out)
    assert net.name == "handd_inferred" and len(net.learned) >= 1
    assert "by the 'person' demonstrator" in out.read_text()
    with pytest.raises(SystemExit) as exit_:  # never replaces a net without --overwrite
        cli.main(["infer-net", "--demos", "5", "--out", str(out)])
    assert exit_.value.code == 2 and "pass --overwrite" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exit_:
        cli.main(["infer-net", "--dataset", "sharerl/x/demos-v0", "--out", str(tmp_path / "other.yaml")])
    assert exit_.value.code == 2 and "--dataset needs --root" in capsys.readouterr().err
