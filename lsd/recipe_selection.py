"""``lsd select``: β and the latent size chosen by validation planning performance, not by loss.

:func:`run_selection` trains one model per (β, latent size) of a grid with
:func:`lsd.train.train_model` (the other settings of
:class:`~wrappers.learning.config.TrainConfig` shared), evaluates each with
``learned:λ`` (default λ = 0.5) at one sample budget (default N = 200) on
validation problems with :func:`lsd.evaluate.run_evaluation`, and uniform once
beside them, on the same problems and planner. A candidate's score is its
*within-5% fraction*: the share of the problems whose cost is at most 1.05 times
the problem's reference cost, which is uniform's cost at a large budget
(default 2000; the same planner, seeded runs of their own), or, with ``reference``, the cost of an
``lsd reference`` file (read by :func:`lsd.reference.load_reference`). Where the
reference has no cost (nothing solved the problem) the cheapest cost any run
of the selection found stands in, and ``selection.json`` counts those problems.

The chosen candidate has the highest within-5% fraction; ties go to the higher
solved fraction, then the lower held-out loss, then the earlier in the grid.
``OUT/selection.json`` records every candidate's within-5% fraction, solved
fraction and held-out loss, uniform's at N, the chosen one and why;
``OUT/chosen`` is a copy of the chosen model folder (without its checkpoints).
Validation seeds must lie below 100000 (the held-out problems are never tuned
on, nor may a dataset hold them). Everything resumes: a finished candidate model
(its ``training.json`` written with the same settings, on the same data) is kept, and evaluations resume by problem.

Example:
    >>> import tempfile, os
    >>> from lsd.generate import generate_dataset
    >>> from lsd.recipe_selection import SelectConfig, run_selection
    >>> from wrappers.learning.config import TrainConfig
    >>> with tempfile.TemporaryDirectory() as d:
    ...     _ = generate_dataset(os.path.join(d, "data"), "lsd/Geometric2D-v0", 4, n_samples=300, runs=1,
    ...                          states_per_problem=5, progress=False)
    ...     doc = run_selection(SelectConfig("lsd/Geometric2D-v0", [os.path.join(d, "data")], os.path.join(d, "sel"),
    ...                                      betas=(1e-3,), latents=(3,), problems=2, large_budget=300,
    ...                                      train=TrainConfig(steps=20, hidden=(16,), num_threads=1)),
    ...                         progress=False)
    ...     doc["chosen"]["name"], sorted(os.listdir(os.path.join(d, "sel", "chosen")))[:2]
    ('beta0.001-latent3', ['config.json', 'learning_curve.png'])
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import os
import shutil
from dataclasses import dataclass, field
from pathlib import Path

from lsd.dataset_format import read_manifest
from lsd.evaluate import EvalConfig, run_evaluation
from lsd.outputs import check_output_dir
from lsd.reference import load_reference, reference_digest
from lsd.train import train_model
from lsd_envs.worlds.problem_io import write_json_atomic
from planners.core.validation import positive_int, seed_int
from planners.errors import InvalidInput
from wrappers.learning.config import TrainConfig
from wrappers.obstacle_sets import CONDITIONS

__all__ = ["HELD_OUT_SEED", "SELECTION_FILE", "WITHIN", "Candidate", "SelectConfig", "run_selection",
           "within_fraction"]

#: the first held-out seed: validation seeds stay below it
HELD_OUT_SEED = 100_000
#: the selection's record in the output folder
SELECTION_FILE = "selection.json"
#: a run is "within 5%" when its cost is at most this times the reference cost
WITHIN = 1.05
#: TrainConfig fields set per candidate; fields set from the data or that do not change the model (not compared)
_PER_CANDIDATE = ("beta", "latent_dim")
_NOT_COMPARED = ("recon_weights", "grid_shape", "num_threads", "tensorboard_dir", "device", "checkpoint_every")


@dataclass(frozen=True)
class Candidate:
    """One point of the grid: its β, latent size and folder name (``beta<β>-latent<k>``)."""

    beta: float
    latent_dim: int

    @property
    def name(self) -> str:
        return f"beta{self.beta:g}-latent{self.latent_dim}"


@dataclass
class SelectConfig:
    """What to select over and how to judge, validated on construction.

    Attributes:
        env_id: registered environment id.
        data: dataset folders (``lsd generate --out``); several: each model on their union.
        out: output folder (``candidates/``, ``uniform/``, ``selection.json``, ``chosen/``).
        betas: KL weights β of the grid.
        latents: latent sizes of the grid.
        train: the shared training settings (β and ``latent_dim`` are set per candidate).
        dependent, recon_weights, grid_cnn, condition: as :func:`lsd.train.train_model` (``condition``
            ``"boxes"``: every candidate conditions on the problem's boxes as a set).
        validation_seed: seed of the first validation problem (its problems must stay below 100000).
        problems: number of validation problems.
        budget: the sample budget N the candidates are judged at.
        large_budget: uniform's large budget whose cost is the reference (without ``reference``).
        lam: the learned share λ of the judged ``learned:λ`` mixture.
        reference: an ``lsd reference`` file for the validation problems (instead of uniform at ``large_budget``).
        planner, planner_kwargs, env_kwargs, workers: as :class:`lsd.evaluate.EvalConfig`.
    """

    env_id: str
    data: list
    out: str
    betas: tuple[float, ...] = (1e-3, 4e-3, 1e-2)
    latents: tuple[int, ...] = (3, 6, 8)
    train: TrainConfig = field(default_factory=TrainConfig)
    dependent: int = 1
    recon_weights: object = "auto"
    grid_cnn: bool = False
    condition: str = "vector"
    validation_seed: int = 50_000
    problems: int = 50
    budget: int = 200
    large_budget: int = 2000
    lam: float = 0.5
    reference: str | None = None
    planner: str = "fmt"
    planner_kwargs: dict = field(default_factory=dict)
    env_kwargs: dict = field(default_factory=dict)
    workers: int = 1

    def __post_init__(self) -> None:
        self.data = [os.fspath(d) for d in ([self.data] if isinstance(self.data, (str, os.PathLike)) else self.data)]
        if not self.data:
            raise InvalidInput("data", "one dataset folder or more", self.data)
        self.betas = tuple(self.betas)
        if not self.betas or any(isinstance(b, bool) or not isinstance(b, (int, float)) or not math.isfinite(b)
                                 or b <= 0 for b in self.betas) or len(set(self.betas)) != len(self.betas):
            raise InvalidInput("betas", "distinct positive numbers", self.betas)
        self.latents = tuple(self.latents)
        if not self.latents or any(isinstance(k, bool) or not isinstance(k, int) or k < 1 for k in self.latents) \
                or len(set(self.latents)) != len(self.latents):
            raise InvalidInput("latents", "distinct integers >= 1", self.latents)
        if not isinstance(self.train, TrainConfig):
            raise InvalidInput("train", "a TrainConfig", self.train)
        positive_int(self.problems, "problems")
        seed_int(self.validation_seed, "validation_seed", count=self.problems)
        last = self.validation_seed + self.problems - 1
        if last >= HELD_OUT_SEED:
            raise InvalidInput("validation_seeds", f"validation seeds below {HELD_OUT_SEED} ({HELD_OUT_SEED}+ are the "
                               f"held-out problems, never tuned on; {self.problems} problems from "
                               f"{self.validation_seed} reach {last})", self.validation_seed)
        positive_int(self.budget, "budget")
        positive_int(self.large_budget, "large_budget")
        if isinstance(self.lam, bool) or not isinstance(self.lam, (int, float)) or not 0 < self.lam <= 1:
            raise InvalidInput("lam", "a learned share λ in (0, 1]", self.lam)
        if self.condition not in CONDITIONS:
            raise InvalidInput("condition", f"one of {list(CONDITIONS)}", self.condition)
        if self.condition == "boxes" and self.grid_cnn:
            raise InvalidInput("grid_cnn", "False with condition 'boxes' (the boxes replace the grid)", self.grid_cnn)
        if self.reference is not None:
            self.reference = os.fspath(self.reference)
        check_output_dir(self.out, "out")

    def candidates(self) -> list[Candidate]:
        """The grid, β-major in the given orders."""
        return [Candidate(float(b), int(k)) for b in self.betas for k in self.latents]

    def seeds(self) -> list[int]:
        return list(range(self.validation_seed, self.validation_seed + self.problems))


def _eval(config: SelectConfig, out: Path, samplers: list[str], budgets: list[int], model: str | None,
          progress: bool) -> list[dict]:
    return run_evaluation(EvalConfig(
        env_id=config.env_id, samplers=samplers, budgets=budgets, problems=config.problems, planner=config.planner,
        first_seed=config.validation_seed, model=model, workers=config.workers, out=os.fspath(out),
        env_kwargs=config.env_kwargs, plots=False, planner_kwargs=config.planner_kwargs), progress=progress)


def _data_checks(config: SelectConfig) -> str | None:
    """The datasets' identity as :func:`lsd.train.train_model` records it (None where a manifest lacks one);
    refuses validation seeds that a dataset holds (they would be trained on)."""
    hashes = []
    first, last = config.validation_seed, config.validation_seed + config.problems - 1
    for folder in config.data:
        manifest = read_manifest(Path(folder)) or {}
        seeds = manifest.get("seeds") or {}
        lo, count = seeds.get("first"), seeds.get("count")
        if isinstance(lo, int) and isinstance(count, int) and lo <= last and first < lo + count:
            raise InvalidInput("validation_seeds", f"seeds no dataset holds ({folder} holds {lo}–{lo + count - 1}; "
                               f"the validation problems are {first}–{last})", config.validation_seed)
        hashes.append(manifest.get("dataset_sha256"))
    if any(h is None for h in hashes):
        return None
    return hashes[0] if len(hashes) == 1 else hashlib.sha256("\n".join(hashes).encode()).hexdigest()


def _finished(model_dir: Path, settings: TrainConfig, data_hash: str | None, condition: str = "vector") -> bool:
    """Whether ``model_dir`` holds a finished training with these settings on these data (else: train, or
    resume)."""
    record = model_dir / "training.json"
    if not (record.is_file() and (model_dir / "model.safetensors").is_file()):
        return False
    saved = json.loads(record.read_text()).get("config", {})
    wanted = json.loads(json.dumps(settings.record()))
    differ = sorted(k for k in wanted if k not in _NOT_COMPARED and saved.get(k) != wanted[k])
    if (saved.get("set_shape") is not None) != (condition == "boxes"):  # a set encoder or none
        differ.append("condition")
    if data_hash is not None and (model_dir / "config.json").is_file():
        if json.loads((model_dir / "config.json").read_text()).get("data_manifest_hash") != data_hash:
            differ.append("data")
    if differ:
        raise InvalidInput("out", f"a fresh folder or one whose candidates were trained with the same settings "
                           f"({model_dir}: {', '.join(differ)} differ)", str(model_dir.parent.parent))
    return True


def _train(config: SelectConfig, candidate: Candidate, model_dir: Path, data_hash: str | None,
           progress: bool) -> tuple[bool, dict]:
    """Train (or keep) one candidate's model; whether it was trained now, and its training.json."""
    settings = dataclasses.replace(config.train, beta=candidate.beta, latent_dim=candidate.latent_dim)
    trained = not _finished(model_dir, settings, data_hash, config.condition)
    if trained:
        kwargs = {f.name: getattr(settings, f.name) for f in dataclasses.fields(settings)
                  if f.name not in ("recon_weights", "grid_shape")}
        train_model(config.env_id, config.data if len(config.data) > 1 else config.data[0], model_dir,
                    dependent=config.dependent, recon_weights=config.recon_weights, grid_cnn=config.grid_cnn,
                    condition=config.condition, progress=progress, **kwargs)
    return trained, json.loads((model_dir / "training.json").read_text())


def _costs(rows: list[dict], sampler: str, budget: int | None = None) -> dict[int, float]:
    """Seed -> the cheapest cost (NaN: unsolved) of ``sampler``'s rows (at ``budget``, or every budget)."""
    out: dict[int, float] = {}
    for r in rows:
        if r["sampler"] == sampler and (budget is None or int(r["n_samples"]) == budget):
            cost = float(r["cost"]) if r["success"] else math.nan
            prev = out.get(int(r["seed"]), math.nan)
            out[int(r["seed"])] = cost if math.isnan(prev) else (prev if math.isnan(cost) else min(prev, cost))
    return out


def within_fraction(costs: dict[int, float], reference: dict[int, float]) -> float:
    """The share of ``reference``'s seeds whose cost is at most :data:`WITHIN` times the reference cost (an
    unsolved run, NaN, never is).

    Example:
        >>> within_fraction({1: 1.0, 2: 1.2, 3: float("nan")}, {1: 1.0, 2: 1.0, 3: 1.0})
        0.3333333333333333
    """
    hits = sum(1 for s, ref in reference.items() if costs.get(s, math.nan) <= WITHIN * ref)
    return hits / len(reference)


def run_selection(config: SelectConfig, progress: bool = True) -> dict:
    """Train, evaluate and choose (or resume); writes ``selection.json`` and ``chosen/``; returns the record.

    Raises:
        InvalidInput: ``out`` holds candidates trained with other settings or data; validation seeds a dataset
            holds; a bad reference file.
        DatasetError: as :func:`lsd.train.train_model`.
        JobInterrupted: SIGINT or SIGTERM (what is finished is kept; the same call resumes).
    """
    out = check_output_dir(config.out, "out")
    seeds = config.seeds()
    data_hash = _data_checks(config)
    file_ref = None
    if config.reference is not None:  # checked before any training
        file_ref = load_reference(config.reference, config.env_id, seeds, env_kwargs=config.env_kwargs,
                                  field="reference")
    uniform_budgets = [config.budget] if file_ref is not None else sorted({config.budget, config.large_budget})
    uniform_rows = _eval(config, out / "uniform", ["uniform"], uniform_budgets, None, progress)
    learned = f"learned:{config.lam:g}"
    results = []
    for cand in config.candidates():
        model_dir = out / "candidates" / cand.name / "model"
        trained, record = _train(config, cand, model_dir, data_hash, progress)
        rows = _eval(config, out / "candidates" / cand.name / "eval", [learned], [config.budget],
                     os.fspath(model_dir), progress)
        results.append((cand, trained, record, _costs(rows, learned)))
    uniform_at_n = _costs(uniform_rows, "uniform", config.budget)
    base = file_ref if file_ref is not None else _costs(uniform_rows, "uniform", config.large_budget)
    found = [uniform_at_n] + [c for *_, c in results]
    reference, stand_ins = {}, 0
    for s in seeds:
        ref = base.get(s, math.nan)
        if math.isnan(ref):  # nothing the reference ran solved it: the cheapest cost found here stands in
            stand_ins += 1
            ref = min((c[s] for c in found if not math.isnan(c.get(s, math.nan))), default=math.nan)
        reference[s] = ref
    entries = []
    for cand, trained, record, costs in results:
        final = record.get("final") or {}
        entries.append({"name": cand.name, "beta": cand.beta, "latent_dim": cand.latent_dim,
                        "within_5pct": within_fraction(costs, reference),
                        "solved": sum(not math.isnan(costs.get(s, math.nan)) for s in seeds) / len(seeds),
                        "held_out_loss": final.get("val_loss"), "trained_now": trained,
                        "model": os.fspath(Path("candidates") / cand.name / "model")})

    def key(e):
        loss = e["held_out_loss"]
        return (e["within_5pct"], e["solved"], -(loss if loss is not None else math.inf))

    chosen = max(entries, key=key)  # max keeps the first of equal keys: the earlier in the grid
    ties = [e["name"] for e in entries if e is not chosen and e["within_5pct"] == chosen["within_5pct"]]
    why = (f"highest within-5% fraction of {learned} at N = {config.budget} on {len(seeds)} validation problems "
           f"({chosen['within_5pct']:.3f}; uniform {within_fraction(uniform_at_n, reference):.3f})")
    if ties:
        why += f"; tied with {', '.join(ties)}, broken by solved fraction, then held-out loss, then grid order"
    doc = {
        "env_id": config.env_id, "sampler": learned, "planner": config.planner, "budget": config.budget,
        "validation_seeds": [seeds[0], seeds[-1]], "problems": len(seeds), "within": WITHIN,
        "reference": ({"file": config.reference, "sha256": reference_digest(config.reference)} if file_ref is not None
                      else {"uniform_budget": config.large_budget}),
        "reference_stand_ins": stand_ins,
        "uniform": {"within_5pct": within_fraction(uniform_at_n, reference),
                    "solved": sum(not math.isnan(uniform_at_n.get(s, math.nan)) for s in seeds) / len(seeds)},
        "train": {k: v for k, v in json.loads(json.dumps(config.train.record())).items() if k not in _PER_CANDIDATE},
        "data": config.data, "candidates": entries, "chosen": {"name": chosen["name"], "why": why},
    }
    chosen_dir = out / "chosen"
    if chosen_dir.exists():
        shutil.rmtree(chosen_dir)
    shutil.copytree(out / chosen["model"], chosen_dir, ignore=shutil.ignore_patterns("checkpoints"))
    write_json_atomic(out / SELECTION_FILE, doc)
    return doc
