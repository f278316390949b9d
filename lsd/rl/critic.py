"""A critic for a policy that shipped without one: its value V^π fitted to its own rollouts.

The actor is deterministic and so are the box-world envs, so a rollout toward a goal g gives the
exact value of every state s it visits: T steps left to g where it reaches g, "never" where it
does not (the episode limit or a collision). :func:`fit_critic` rolls the actor out on training
problems (seeds ``first_seed ..``: the env's own start and goal, or a free state drawn uniformly
in place of either, so the critic also knows goals that are not the problem's), regresses
v = 1 − γ^T (1 for never) with a sigmoid MLP on the actor's own input, and
:func:`lsd.rl.policy.save_critic` adds it to the policy folder (``critic.safetensors``).
The actor is not changed.

Example (a tiny fit; the shipped critics are fitted with ``python -m lsd.rl.critic FOLDER``):
    >>> import shutil, tempfile
    >>> from lsd.rl.critic import fit_critic
    >>> from lsd.rl.policy import load_policy
    >>> from lsd.rl.shipped import shipped_policy_dir
    >>> with tempfile.TemporaryDirectory() as d:
    ...     _ = shutil.copytree(shipped_policy_dir("geometric2d"), d, dirs_exist_ok=True)
    ...     report = fit_critic(d, episodes=4, epochs=2)
    ...     policy = load_policy(d)
    >>> policy.critic is not None, report["episodes"]
    (True, 4)
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np

from lsd.rl.policy import load_policy, save_critic
from planners.samplers import UniformSampler

__all__ = ["fit_critic", "rollout_values"]

#: the discount of v = 1 − γ^T (SAC's and the shipped policies' γ)
GAMMA = 0.95


def rollout_values(policy, env, problem: dict, limit: int) -> tuple[dict, np.ndarray]:
    """Roll ``policy`` out on ``problem`` (a JSON dict); the visited states' observations (a dict of (n, size)
    arrays) and their steps to the goal (n,), inf where the rollout never reaches it."""
    obs, _ = env.reset(options={"problem": problem})
    base = env.unwrapped
    goal = base.problem.goal
    seen, solved_at = [obs], None
    for t in range(limit):
        if goal.contains_state(base.state):
            solved_at = t
            break
        raw, _, _, _, info = base.step(np.asarray(policy.act(obs), dtype=np.float32))
        if info["collision"]:
            break
        obs = env.observation(raw)
        seen.append(obs)
    else:
        solved_at = limit if goal.contains_state(base.state) else None
    steps = np.full(len(seen), np.inf) if solved_at is None else solved_at - np.arange(len(seen), dtype=np.float64)
    return {k: np.stack([np.asarray(o[k], np.float64) for o in seen]) for k in policy.obs_keys}, steps


def _collect(policy, env_id: str, episodes: int, first_seed: int, rng: np.random.Generator, limit: int):
    env = policy.make_env(env_id)
    feats, targets = [], []
    for e in range(episodes):
        env.reset(seed=first_seed + e)
        base = env.unwrapped
        problem = base.problem_dict()
        free = UniformSampler(base.problem, rng=rng).sample(2)
        choice = int(rng.integers(4))  # 0: the problem's own, 1: a free goal, 2: a free start, 3: both
        if choice & 1:
            problem = {**problem, "goal": free[0].tolist()}
        if choice & 2:
            problem = {**problem, "start": free[1].tolist()}
        try:
            obs, steps = rollout_values(policy, env, problem, limit)
        except Exception:  # noqa: BLE001 - a drawn start inside the goal ball or another refused problem: skip it
            continue
        feats.append(policy.features(obs))
        targets.append(np.where(np.isfinite(steps), 1.0 - GAMMA ** np.minimum(steps, 1e6), 1.0))
    env.close()
    return np.concatenate(feats), np.concatenate(targets)


def fit_critic(folder, *, env_id: str | None = None, episodes: int = 2000, first_seed: int = 0, epochs: int = 30,
               net_arch=(128, 128), seed: int = 0) -> dict:
    """Fit the critic of the policy in ``folder`` on ``episodes`` rollouts (training seeds ``first_seed ..``)
    and save it there; returns what was done (also recorded as ``config.json``'s ``critic``)."""
    import torch

    policy = load_policy(folder)
    env_id = env_id or policy.env_id
    rng = np.random.default_rng(seed)
    torch.manual_seed(seed)
    limit = int(policy.max_episode_steps or 200)
    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        x, y = _collect(policy, env_id, episodes, first_seed, rng, limit)
    collected = time.perf_counter() - t0
    sizes = [x.shape[1], *net_arch]
    layers = []
    for a, b in zip(sizes[:-1], sizes[1:]):
        layers += [torch.nn.Linear(a, b), torch.nn.ReLU()]
    net = torch.nn.Sequential(*layers, torch.nn.Linear(sizes[-1], 1)).double()
    opt = torch.optim.Adam(net.parameters(), lr=1e-3)
    xt, yt = torch.from_numpy(x), torch.from_numpy(y)
    loss_fn = torch.nn.BCEWithLogitsLoss()
    order = np.arange(len(x))
    for _ in range(epochs):
        rng.shuffle(order)
        for i in range(0, len(order), 512):
            idx = torch.from_numpy(order[i:i + 512])
            opt.zero_grad()
            loss = loss_fn(net(xt[idx])[:, 0], yt[idx])
            loss.backward()
            opt.step()
    with torch.no_grad():
        pred = torch.sigmoid(net(xt)[:, 0]).numpy()
    linears = [m for m in net if isinstance(m, torch.nn.Linear)]
    arrays = {}
    for i, m in enumerate(linears[:-1]):
        arrays[f"critic.layers.{i}.weight"] = m.weight.detach().numpy()
        arrays[f"critic.layers.{i}.bias"] = m.bias.detach().numpy()
    arrays["critic.head.weight"], arrays["critic.head.bias"] = linears[-1].weight.detach().numpy(), linears[-1].bias.detach().numpy()
    report = {"net_arch": list(net_arch), "gamma": GAMMA, "target": "1 - gamma^T, 1 where the actor never reaches the goal",
              "fitted_on": env_id, "episodes": int(episodes), "first_seed": int(first_seed), "samples": int(len(x)),
              "reached_share": float(np.mean(y < 1.0)), "epochs": int(epochs),
              "train_mae": float(np.mean(np.abs(pred - y))), "wall_time_s": round(time.perf_counter() - t0, 1),
              "rollout_time_s": round(collected, 1)}
    save_critic(folder, arrays, report)
    return report


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(prog="python -m lsd.rl.critic", description=__doc__.split("\n\n")[0])
    parser.add_argument("folder", help="a policy folder (the critic is added to it)")
    parser.add_argument("--episodes", type=int, default=2000)
    parser.add_argument("--epochs", type=int, default=30)
    parser.add_argument("--first-seed", type=int, default=0)
    args = parser.parse_args(argv)
    print(fit_critic(args.folder, episodes=args.episodes, epochs=args.epochs, first_seed=args.first_seed))
    return 0


if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
