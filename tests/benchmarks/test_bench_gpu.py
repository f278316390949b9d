"""The prepared GPU check runs (CPU rows only here) and ``--device`` is validated where CUDA is missing."""

import importlib.util
from pathlib import Path

import pytest

torch = pytest.importorskip("torch")

from lsd.cli import main  # noqa: E402
from planners.errors import InvalidInput  # noqa: E402
from wrappers.learning.training import TrainConfig  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]


def _bench():
    spec = importlib.util.spec_from_file_location("bench_gpu", ROOT / "benchmarks" / "bench_gpu.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_gpu_benchmark_writes_its_table_and_the_end_to_end_run(tmp_path):
    out = tmp_path / "gpu.md"
    assert _bench().main(["--steps", "3", "--batches", "64", "--out", str(out), "--json", str(tmp_path / "g.json")]) == 0
    text = out.read_text()
    assert "| geometric2d | cpu |" in text and "| narrow_passage | cpu |" in text
    assert '"train_rc": 0' in text and '"samples_finite": true' in text
    if not torch.cuda.is_available():
        assert "CUDA not available" in text and "| cuda |" not in text


@pytest.mark.skipif(torch.cuda.is_available(), reason="this machine has CUDA")
def test_cuda_without_a_gpu_is_a_clear_error(tmp_path, capsys):
    with pytest.raises(InvalidInput, match="cuda.is_available"):
        TrainConfig(device="cuda")
    for device, says in (("cuda", "cuda.is_available"), ("warp-drive", "a torch device")):
        assert main(["train", "--env", "lsd/Geometric2D-v0", "--data", str(tmp_path), "--out", str(tmp_path / "m"),
                     "--device", device]) == 2
        err = capsys.readouterr().err
        assert "device" in err and says in err and device in err


@pytest.mark.skipif(torch.cuda.is_available(), reason="this machine has CUDA")
def test_rl_training_on_cuda_without_a_gpu_is_refused_not_run_on_the_cpu(tmp_path):
    pytest.importorskip("stable_baselines3")
    from lsd.rl.config import RLConfig

    with pytest.raises(InvalidInput, match="cuda.is_available"):
        RLConfig(env_id="lsd/Geometric2D-v0", out=str(tmp_path / "p"), device="cuda")
