"""The lane change (the paper's Fig. 16): learned joint states of two cars against the scripted drivers and uniform.

The paper only looks at this distribution qualitatively ("beyond the reach of sampling-based motion planning
with uniform samples"); here every sentence of it is a claim with a measure:

* **Samples** (:func:`sample_study`, no planning): learned samples (``learned:1`` of the shipped model
  ``lane_change``), uniform samples and the scripted drivers (:mod:`lsd.drivers`) on held-out starts (seeds
  100000+), and on one fixed start (:func:`fixed_start`: red behind and faster, the drivers' pilot rollouts
  ending in both orders) ``rollouts`` driver episodes (episode seeds 0, 1, …): the drivers' own distribution
  for that start. Measured: the share of samples valid (no overlap,
  on the road, lateral acceleration in the limit) and free of car–car overlap; among rows where neither car
  moves laterally (``|ẏ| < 0.3`` m/s), the share of cars within 0.5 m of a lane centre; the mean ``ẋ``; the
  share of samples with red ahead (``x_r > x_b``) against the share of the rollouts' recorded states.
* **Planning** (the runs ``uniform`` and ``learned``: ``lsd evaluate`` with FMT* on the same held-out problems,
  one cost group): uniform's success
  at every N <= 2000, learned's at N = 1000, the planned cost over the drivers' cost (their jerk integrated
  under the same ``J``) on the problems both solve, the median planning time at N = 1000.

Figures: ``fig16.png`` (the setup; learned samples on the fixed start where red leads and where it trails,
over the training demonstrations' positions in black) and ``lane_change_metrics.png`` (histograms of the lane
offset, ``ẋ`` and the gap ``x_r − x_b``: rollouts, learned, uniform).

Example:
    >>> import numpy as np
    >>> from lsd.experiments.lane_change import lane_offsets, overlap_free
    >>> s = np.zeros((2, 12)); s[:, [4, 6]] = 30.0; s[:, [1, 3]] = 1.875, 5.625
    >>> s[1, 2] = s[1, 0] = 50.0; s[1, 3] = 2.5                    # second: blue beside red, overlapping
    >>> lane_offsets(s).round(3).tolist(), overlap_free(s).tolist()     # blue 0.625 m off lane 0's centre
    ([[0.0, 0.0], [0.0, 0.625]], [True, False])
"""

from __future__ import annotations

import functools
import math
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure

from lsd.drivers import demonstrations, drive, lane_change_world
from lsd.experiments.base import EVALUATION_SEED, Claim, Experiment, Run, median_time, reference_kind
from lsd.measures import RESAMPLES, SEED, Estimate, Evaluation, at_least, at_most
from lsd.plots import plot_convergence
from lsd.shipped import shipped_model_dir
from lsd_envs.registration import make_env
from lsd_envs.worlds.lane_change import LANE_WIDTH, LANES, ROAD_LENGTH, LaneChangeValidity, lane_centers
from wrappers.samplers import cached_model

__all__ = ["LANE_CHANGE", "LC_BUDGETS", "SampleStudy", "StudySize", "lane_offsets", "overlap_free",
           "sample_study"]

ENV_ID = "lsd/LaneChange-v0"
MODEL = "lane_change"
LC_BUDGETS = (100, 200, 500, 1000, 2000)
#: held-out problems of the planning runs (sized to a shared 2-core machine: benchmarks/RESULTS.md section 21)
PROBLEMS = 25
#: the first candidate of the fixed start of Fig. 16 and of the drivers' rollouts (:func:`fixed_start`)
FIXED_SEED = EVALUATION_SEED
#: the episode seeds of the pilot rollouts that pick the fixed start (apart from the rollouts measured: 0, 1, …)
PILOT_SEED = 10_000
#: "not changing lanes": both cars' |ẏ| below this (m/s); "at a lane centre": within this of one (m)
STILL_VY, CENTRE_TOL = 0.3, 0.5
#: thresholds of the verdicts: valid share, lane-centre share and red-leads share differences, ẋ difference (m/s)
VALID_SHARE, CENTRE_POINTS, SPEED_DIFF, LEADS_POINTS = 0.99, 0.05, 1.0, 0.10
#: uniform "fails": solves at most this share at every N <= 2000; learned "succeeds": at least this at N = 1000
UNIFORM_FAILS, LEARNED_SUCCEEDS, PLAN_N, PLAN_SECONDS = 0.05, 0.8, 1000, 2.0


@dataclass(frozen=True)
class StudySize:
    """How many driver rollouts from the fixed start, samples per start, held-out starts, training problems
    (the demonstrations drawn in black in Fig. 16), candidates for the fixed start and pilot rollouts on each
    (0: the first candidate is the fixed start)."""

    rollouts: int
    samples: int
    starts: int
    training: int
    candidates: int = 20
    pilot: int = 0


FULL, QUICK = StudySize(200, 1000, 100, 200, pilot=16), StudySize(8, 200, 2, 4)


def fixed_start(candidates: int, pilot: int) -> int:
    """The seed of Fig. 16's start: the first held-out problem where red starts behind blue and faster (the
    paper's case) and ``pilot`` driver rollouts (episode seeds 10000, …) end in both orders, red ahead in at
    least half; else the first such start with both orders; else the first candidate. Only the drivers are
    read, never a model. ``pilot = 0``: the first candidate."""
    if pilot <= 0:
        return FIXED_SEED
    split = []
    for seed in range(FIXED_SEED, FIXED_SEED + candidates):
        spec = lane_change_world(seed)
        if not (spec.start[0] < spec.start[2] and spec.start[4] > spec.start[6]):
            continue
        leads = [ep.red_leads for ep in (drive(spec, PILOT_SEED + r) for r in range(pilot)) if ep.accepted]
        if leads and 0 < sum(leads) < len(leads):
            if 2 * sum(leads) >= len(leads):
                return seed
            split.append(seed)
    return split[0] if split else FIXED_SEED


def lane_offsets(states) -> np.ndarray:
    """Each car's ``y`` minus its nearest lane centre's (n, 2)."""
    y = np.asarray(states, dtype=np.float64)[:, [1, 3]]
    centres = lane_centers()
    return y - centres[np.argmin(np.abs(y[..., None] - centres), axis=-1)]


def overlap_free(states) -> np.ndarray:
    """Whether the two cars' bodies do not overlap (n,): the exact test of :class:`LaneChangeValidity` on a road
    too wide to matter (both cars moved by the same lateral offset, which leaves their overlap as it is)."""
    x = np.array(states, dtype=np.float64)
    x[:, [1, 3]] += 5e5
    return LaneChangeValidity(road_width=1e6).geometry_valid(x)


@dataclass
class SampleStudy:
    """Samples of the learned model, uniform and the drivers (:func:`sample_study`); ``(n, 12)`` arrays.

    Attributes:
        size: the study's size.
        fixed: the fixed start's world; ``fixed_seed`` its seed (:func:`fixed_start`).
        rollouts: the accepted rollouts' states from the fixed start (20 per episode, evenly in time).
        rollout_leads: per accepted rollout, whether red leads at its end.
        rollout_episodes: the rollouts tried.
        learned, uniform: samples on the fixed start.
        heldout_learned, heldout_uniform: samples on every held-out start, stacked; ``heldout_start`` the start
            (its seed) of each row.
        heldout_demos: the drivers' demonstrations of the held-out starts (those accepted), ``heldout_demo_start``
            their seeds; ``demo_costs``: seed -> the accepted demonstration's cost.
        training: the training demonstrations' states (seeds 0, 1, …).
    """

    size: StudySize
    fixed: object
    fixed_seed: int
    rollouts: np.ndarray
    rollout_leads: np.ndarray
    rollout_episodes: int
    learned: np.ndarray
    uniform: np.ndarray
    heldout_learned: np.ndarray
    heldout_uniform: np.ndarray
    heldout_start: np.ndarray
    heldout_demos: np.ndarray
    heldout_demo_start: np.ndarray
    demo_costs: dict
    training: np.ndarray


@functools.cache
def _env():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        return make_env(ENV_ID)


def sample_study(model, size: StudySize, learned: Callable | None = None) -> SampleStudy:
    """Draw every sample the sample claims and the figures read (deterministic: fixed seeds throughout).

    Args:
        model: the model folder of the learned samples: the CVAE's own draws (``z`` from seed 0), before the
            learned sampler's rejection of invalid states (every state of a dependent set); uniform samples are
            the state box's, before rejection too.
        size: how many of each (:data:`FULL`, :data:`QUICK`).
        learned: instead of the model, ``learned(problem, conditioning, n) -> (n, 12)`` states.
    """
    env = _env()

    def draw(seed: int, n: int):
        env.reset(seed=int(seed))
        base = env.unwrapped
        if learned is None:  # a model of dependent sets decodes k consecutive states per row
            cvae = cached_model(model)[0]
            k = cvae.x_dim // base.problem.dim
            rows = -(-n // k)
            states = cvae.sample_numpy(base.conditioning_vector(), rows, rng=0).reshape(rows * k, -1)[:n]
        else:
            states = learned(base.problem, base.conditioning_vector(), n)
        uniform = base.problem.space.sample_uniform(n, np.random.default_rng(0))
        return base, np.asarray(states, dtype=np.float64), uniform

    fixed_seed = fixed_start(size.candidates, size.pilot)
    base, fixed_learned, fixed_uniform = draw(fixed_seed, size.samples)
    fixed = base.world
    episodes = [drive(fixed, seed) for seed in range(size.rollouts)]
    kept = [ep for ep in episodes if ep.accepted]
    seeds = range(EVALUATION_SEED, EVALUATION_SEED + size.starts)
    parts = [draw(seed, size.samples)[1:] for seed in seeds]
    demos = demonstrations(seeds)
    training = demonstrations(range(size.training))["states"]
    return SampleStudy(
        size=size, fixed=fixed, fixed_seed=fixed_seed,
        rollouts=np.concatenate([ep.evenly(20) for ep in kept]) if kept else np.zeros((0, 12)),
        rollout_leads=np.array([ep.red_leads for ep in kept], dtype=bool), rollout_episodes=len(episodes),
        learned=fixed_learned, uniform=fixed_uniform,
        heldout_learned=np.concatenate([p[0] for p in parts]), heldout_uniform=np.concatenate([p[1] for p in parts]),
        heldout_start=np.repeat(np.array(list(seeds)), size.samples),
        heldout_demos=demos["states"], heldout_demo_start=np.repeat(demos["seeds"], 20),
        demo_costs=dict(zip(demos["seeds"].tolist(), demos["costs"].tolist())), training=training)


@functools.cache
def _study(quick: bool) -> SampleStudy:
    return sample_study(shipped_model_dir(MODEL), QUICK if quick else FULL)


def _is_quick(rows_by_run) -> bool:
    """Whether the rows are those of the quick form (its budgets)."""
    return max(r["n_samples"] for rows in rows_by_run.values() for r in rows) <= max(LANE_CHANGE.runs[0].quick_budgets)


def _evaluation(rows_by_run) -> Evaluation:
    """Both runs on their (the same) problems: series ``uniform`` (run ``uniform``) and ``learned:0.5`` (run
    ``learned``)."""
    rows = [r for run in ("uniform", "learned") for r in rows_by_run[run]]
    return Evaluation(rows_by_run, {"uniform": ("uniform", "uniform"), "learned:0.5": ("learned", "learned:0.5")},
                      reference=reference_kind(rows))


def _bootstrap(values_by_group: list[np.ndarray]) -> Estimate:
    """The mean of per-group means, with a 95% interval resampling the groups (``lsd.measures``' count and seed)."""
    means = np.array([float(np.mean(v)) for v in values_by_group if len(v)])
    if not len(means):
        return Estimate(math.nan, math.nan, math.nan)
    idx = np.random.default_rng(SEED).integers(0, len(means), (RESAMPLES, len(means)))
    boot = means[idx].mean(axis=1)
    return Estimate(float(means.mean()), float(np.percentile(boot, 2.5)), float(np.percentile(boot, 97.5)),
                    count=len(means))


def _by_group(values: np.ndarray, groups: np.ndarray) -> list[np.ndarray]:
    return [values[groups == g] for g in np.unique(groups)]


def _centre_flags(states) -> tuple[np.ndarray, np.ndarray]:
    """Per row: whether it is 'still' (both |ẏ| < 0.3) and the share of its cars at a lane centre."""
    x = np.asarray(states, dtype=np.float64)
    return (np.all(np.abs(x[:, [5, 7]]) < STILL_VY, axis=1),
            np.mean(np.abs(lane_offsets(x)) < CENTRE_TOL, axis=1))


# ------------------------------------------------------------------ claims on samples
def _valid(rows_by_run) -> tuple[str, bool | None]:
    """Learned samples valid: the share over held-out starts (interval over starts) at least 99%."""
    st = _study(_is_quick(rows_by_run))
    base = _env().unwrapped
    parts = {}
    for name, states, starts in (("learned", st.heldout_learned, st.heldout_start),
                                 ("uniform", st.heldout_uniform, st.heldout_start),
                                 ("drivers", st.heldout_demos, st.heldout_demo_start)):
        ok, free = np.zeros(len(states), bool), overlap_free(states) if len(states) else np.zeros(0, bool)
        for seed in np.unique(starts):
            base.reset(seed=int(seed))
            sel = starts == seed
            ok[sel] = base.problem.is_valid(states[sel])
        parts[name] = (_bootstrap(_by_group(ok.astype(float), starts)), _bootstrap(_by_group(free.astype(float), starts)))
    text = "; ".join(f"{k} valid {v[0].text(percent=True)}, no car–car overlap {v[1].text(percent=True)}"
                     for k, v in parts.items())
    return (f"{text} ({st.size.starts} held-out starts × {st.size.samples} samples; valid = in the bounds, no "
            "overlap, on the road, |a_lat| ≤ 4)", at_least(parts["learned"][0], VALID_SHARE))


def _lane_centres(rows_by_run) -> tuple[str, bool | None]:
    """Learned samples at lane centres as often as the drivers' (within 5 points) where no car moves laterally."""
    st = _study(_is_quick(rows_by_run))
    est = {}
    for name, states, starts in (("learned", st.heldout_learned, st.heldout_start),
                                 ("uniform", st.heldout_uniform, st.heldout_start),
                                 ("drivers", st.heldout_demos, st.heldout_demo_start)):
        still, share = _centre_flags(states) if len(states) else (np.zeros(0, bool), np.zeros(0))
        est[name] = (_bootstrap(_by_group(share[still], starts[still])) if still.any()
                     else Estimate(math.nan, math.nan, math.nan), int(still.sum()), len(states))
    text = "; ".join(f"{k} {e.text(percent=True)} of cars within {CENTRE_TOL} m ({n} of {m} rows still)"
                     for k, (e, n, m) in est.items())
    gap = est["learned"][0].value - est["drivers"][0].value
    verdict = None if math.isnan(gap) else bool(abs(gap) <= CENTRE_POINTS)
    return f"{text}; learned − drivers {100 * gap:+.1f} points (|ẏ| < {STILL_VY} m/s for both cars)", verdict


def _forward_speed(rows_by_run) -> tuple[str, bool | None]:
    """Learned ẋ per car on the fixed start within 1 m/s of the drivers' rollouts' mean."""
    st = _study(_is_quick(rows_by_run))
    if not len(st.rollouts):
        return f"no accepted rollout of {st.rollout_episodes}", None
    parts, diffs = [], []
    for car, i in (("red", 4), ("blue", 6)):
        r, lrn, uni = st.rollouts[:, i], st.learned[:, i], st.uniform[:, i]
        diffs.append(abs(lrn.mean() - r.mean()))
        parts.append(f"{car} ẋ: learned {lrn.mean():.1f} ± {lrn.std():.1f}, rollouts {r.mean():.1f} ± {r.std():.1f},"
                     f" uniform {uni.mean():.1f} ± {uni.std():.1f} m/s")
    return (f"start {st.fixed_seed}: " + "; ".join(parts) + f" ({len(st.rollout_leads)} rollouts)",
            bool(max(diffs) <= SPEED_DIFF))


def _red_leads(rows_by_run) -> tuple[str, bool | None]:
    """Red ahead in the learned samples of the fixed start as often as in the rollouts' states (±10 points)."""
    st = _study(_is_quick(rows_by_run))
    if not len(st.rollouts):
        return f"no accepted rollout of {st.rollout_episodes}", None
    per_episode = [(ep[:, 0] > ep[:, 2]).astype(float) for ep in np.split(st.rollouts, len(st.rollout_leads))]
    roll = _bootstrap(per_episode)
    learned = float(np.mean(st.learned[:, 0] > st.learned[:, 2]))
    uniform = float(np.mean(st.uniform[:, 0] > st.uniform[:, 2]))
    end = float(np.mean(st.rollout_leads))
    return (f"start {st.fixed_seed}: red ahead in learned {learned:.0%} of samples, in the rollouts' states "
            f"{roll.text(percent=True)} (interval over rollouts), uniform {uniform:.0%}; red leads at the end of "
            f"{end:.0%} of {len(st.rollout_leads)} accepted rollouts ({st.rollout_episodes} tried)",
            bool(abs(learned - roll.value) <= LEADS_POINTS))


# ------------------------------------------------------------------ claims on planning
def _uniform_fails(rows_by_run) -> tuple[str, bool | None]:
    """Uniform FMT* solves at most 5% of the problems at every N <= 2000."""
    ev = _evaluation(rows_by_run)
    ns = [int(n) for n in ev.budgets["uniform"] if n <= 2000]
    solved = {n: ev.solved("uniform", n) for n in ns}
    text = ", ".join(f"N = {n}: {e.text(percent=True)}" for n, e in solved.items())
    return f"uniform FMT\\* solved — {text}", bool(all(e.value <= UNIFORM_FAILS for e in solved.values()))


def _learned_succeeds(rows_by_run) -> tuple[str, bool | None]:
    """Learned:0.5 FMT* solves at least 80% at N = 1000 (not testable without N = 1000)."""
    ev = _evaluation(rows_by_run)
    text = ", ".join(f"N = {int(n)}: {ev.solved('learned:0.5', int(n)).text(percent=True)}"
                     for n in ev.budgets["learned:0.5"])
    if not ev.has("learned:0.5", PLAN_N):
        return f"learned:0.5 solved — {text}; no run at N = {PLAN_N}", None
    return f"learned:0.5 solved — {text}", at_least(ev.solved("learned:0.5", PLAN_N), LEARNED_SUCCEEDS)


def _below_demonstrations(rows_by_run) -> tuple[str, bool | None]:
    """Planned cost (learned:0.5 at the largest N) over the drivers' cost on the same problem below 1: geometric
    mean over the problems both solve, interval over them."""
    st = _study(_is_quick(rows_by_run))
    rows = rows_by_run["learned"]
    top = max(r["n_samples"] for r in rows)
    ratios = [math.log(r["cost"] / st.demo_costs[int(r["seed"])]) for r in rows
              if r["sampler"] == "learned:0.5" and r["n_samples"] == top and r["success"]
              and int(r["seed"]) in st.demo_costs]
    accepted = sum(int(r["seed"]) in st.demo_costs for r in rows if r["sampler"] == "learned:0.5"
                   and r["n_samples"] == top)
    if not ratios:
        return (f"no problem both solved at N = {top} (drivers accepted on {accepted} of the "
                f"{len({r['problem'] for r in rows})} problems)"), None
    est = _bootstrap([np.array([v]) for v in ratios])
    geo = Estimate(math.exp(est.value), math.exp(est.low), math.exp(est.high), count=est.count)
    return (f"learned:0.5 at N = {top} / drivers: {geo.text(3)} on {geo.count} problems (drivers accepted on "
            f"{accepted})", at_most(geo, 1.0))


def _fast(rows_by_run) -> tuple[str, bool | None]:
    """Median FMT* time of learned:0.5 at N = 1000 at most 2 s (not testable without N = 1000)."""
    rows = rows_by_run["learned"]
    if not any(r["n_samples"] == PLAN_N for r in rows):
        top = max(r["n_samples"] for r in rows)
        return f"no run at N = {PLAN_N} (median learned:0.5 at N = {top}: {median_time(rows, 'learned:0.5', top):.2f} s)", None
    lt, ut = median_time(rows, "learned:0.5", PLAN_N), median_time(rows_by_run["uniform"], "uniform", PLAN_N)
    return (f"median time at N = {PLAN_N}: learned:0.5 {lt:.2f} s, uniform {ut:.2f} s (one process each)",
            bool(lt <= PLAN_SECONDS))


# ------------------------------------------------------------------ figures
COLORS = ("tab:red", "tab:blue")


def fig16(study: SampleStudy, path: Path) -> Path:
    """The paper's Fig. 16: (a) the fixed start and the exits, (b) learned samples with red ahead, (c) red behind;
    the training demonstrations' positions in black; a grey line joins the two cars of a sample."""
    fig = Figure(figsize=(12, 7.5), dpi=100)
    axes = fig.subplots(3, 1)
    fig.subplots_adjust(left=0.05, right=0.99, bottom=0.07, top=0.96, hspace=0.45)
    base = _env().unwrapped
    base.reset(seed=study.fixed_seed)
    study.fixed.draw(axes[0], base.problem)
    axes[0].set_title(f"(a) start {study.fixed_seed}: red and blue swap lanes to their exits (bars)", fontsize=9)
    s = study.learned
    lead = s[:, 0] > s[:, 2]
    for ax, sel, label in ((axes[1], lead, "(b) red leads"), (axes[2], ~lead, "(c) red trails")):
        ax.axhspan(0, LANES * LANE_WIDTH, color="0.92", zorder=0)
        ax.axhline(LANE_WIDTH, color="white", ls="--", lw=1)
        t = study.training
        if len(t):
            ax.scatter(np.r_[t[:, 0], t[:, 2]], np.r_[t[:, 1], t[:, 3]], s=0.6, c="k", alpha=0.4, linewidths=0)
        pts = s[sel][:300]
        ax.add_collection(LineCollection(np.stack([pts[:, [0, 1]], pts[:, [2, 3]]], axis=1), colors="0.6",
                                         linewidths=0.4, alpha=0.6))
        for c in range(2):
            ax.scatter(pts[:, 2 * c], pts[:, 2 * c + 1], s=5, color=COLORS[c], linewidths=0)
        ax.set_title(f"{label}: {sel.sum()} of {len(s)} learned samples ({min(sel.sum(), 300)} drawn); training "
                     f"demonstrations in black", fontsize=9)
    for ax in axes:
        ax.set_xlim(0, ROAD_LENGTH)
        ax.set_ylim(-0.5, LANES * LANE_WIDTH + 0.5)
        ax.set_ylabel("y (m)")
    axes[-1].set_xlabel("x (m)")
    fig.savefig(path)
    return path


def metrics_figure(study: SampleStudy, path: Path) -> Path:
    """Histograms on the fixed start: lane offset, ẋ and the gap x_r − x_b of rollouts, learned and uniform."""
    fig = Figure(figsize=(13, 3.6), dpi=100)
    axes = fig.subplots(1, 3)
    fig.subplots_adjust(left=0.05, right=0.99, bottom=0.15, top=0.9, wspace=0.2)
    sets = (("rollouts", study.rollouts, "k"), ("learned", study.learned, "tab:red"),
            ("uniform", study.uniform, "tab:green"))
    what = (("lateral offset from the nearest lane centre (m)", lambda s: lane_offsets(s).ravel(),
             np.linspace(-1.9, 1.9, 39)),
            ("ẋ (m/s)", lambda s: s[:, [4, 6]].ravel(), np.linspace(15, 36, 43)),
            ("gap x_r − x_b (m)", lambda s: s[:, 0] - s[:, 2], np.linspace(-150, 150, 61)))
    for ax, (label, f, bins) in zip(axes, what):
        for name, states, color in sets:
            if len(states):
                ax.hist(f(states), bins=bins, density=True, histtype="step", color=color, lw=1.4,
                        label=f"{name} ({len(states)})")
        ax.set_xlabel(label)
    axes[0].set_ylabel("density")
    axes[0].legend(fontsize=7)
    fig.suptitle(f"start {study.fixed_seed}: {len(study.rollout_leads)} driver rollouts, learned and uniform samples",
                 fontsize=9)
    fig.savefig(path)
    return path


def _figures(out: Path, rows_by_run, quick: bool, env_version: str = "v0") -> list[Path]:
    study = _study(quick)
    path = Path(out) / "convergence.png"   # both runs in one figure (one cost group)
    plot_convergence([r for run in ("uniform", "learned") for r in rows_by_run[run]], path,
                     title="lane-change: uniform and learned:0.5, FMT*")
    return [path, fig16(study, Path(out) / "fig16.png"), metrics_figure(study, Path(out) / "lane_change_metrics.png")]


def _tables(rows_by_run) -> str:
    ev = _evaluation(rows_by_run)
    lines = ["FMT\\* solved, and the paired cost learned:0.5 / uniform on the problems both solve (95% intervals "
             "over problems):", "", "| N | uniform solved | learned:0.5 solved | paired cost learned / uniform | "
             "median time uniform / learned (s) |", "|---|---|---|---|---|"]
    for n in (int(v) for v in ev.budgets["uniform"]):
        paired = ev.paired_cost("learned:0.5", "uniform", n) if ev.has("learned:0.5", n) else None
        lines.append(f"| {n} | {ev.solved('uniform', n).text(percent=True)} | "
                     + (f"{ev.solved('learned:0.5', n).text(percent=True)} | {paired.text(3)} ({paired.count}) | "
                        if paired is not None else "— | — | ")
                     + f"{median_time(rows_by_run['uniform'], 'uniform', n):.2f} / "
                       f"{median_time(rows_by_run['learned'], 'learned:0.5', n):.2f} |")
    return "\n".join(lines) + "\n"


LANE_CHANGE = Experiment(
    name="lane-change", figure="Fig. 16",
    summary="LaneChange (two cars, 12-D): learned joint states against the scripted drivers and uniform; FMT* with "
            "uniform and learned:0.5.",
    runs=(Run("uniform", ENV_ID, ("uniform",), LC_BUDGETS, "fmt", None, problems=PROBLEMS, quick_budgets=(100, 200),
              quick_problems=2),
          Run("learned", ENV_ID, ("learned:0.5",), LC_BUDGETS, "fmt", MODEL, problems=PROBLEMS,
              quick_budgets=(100, 200), quick_problems=2)),
    cost_groups=(("uniform", "learned"),),
    convergence=False,
    claims=(Claim("each sample is not in self collision (Fig. 16)", _valid),
            Claim("a preference towards the centre of lanes", _lane_centres),
            Claim("the preference to maintain forward velocity", _forward_speed),
            Claim("red passes blue in most samples (red-ahead share as in the drivers' rollouts from that start)",
                  _red_leads),
            Claim("beyond the reach of sampling-based planning with uniform samples (FMT\\* at N ≤ 2000)",
                  _uniform_fails),
            Claim("(issue #25) learned sampling plans it: ≥ 80% solved at N = 1000", _learned_succeeds),
            Claim("(ours) the planned cost is below the drivers' (same J)", _below_demonstrations),
            Claim("(ours) a plan at N = 1000 takes ≤ 2 s", _fast)),
    figures=_figures,
    tables=_tables,
    notes=("The paper's 22 states are not listed; here 12, the data source's own (p, v, a) per car (the bicycle's "
           "other 10 follow from them: `lsd_envs.envs.lane_change.bicycle_observation`).",
           "The demonstrations are the scripted drivers of `lsd.drivers` (no human data); the rollouts are "
           "episode seeds 0, 1, … from the fixed start, the rejected ones left out. The fixed start is the first "
           "held-out problem where red starts behind and faster and 16 pilot rollouts (episode seeds 10000+) end in "
           "both orders, red ahead in at least half, else the first where they end in both orders (`fixed_start`: "
           "the drivers only, no model; the quick form takes the first held-out problem).",
           "The sample claims are measured on samples drawn here (`lsd.experiments.lane_change.sample_study`), not "
           "on results.csv."),
)
