"""The RL baseline: stable-baselines3 policies trained on the lsd envs, evaluated on the planners' problems.

* :mod:`lsd.rl.envs` — the RL-ready env options a policy trains with and the entries it reads;
* :mod:`lsd.rl.config` — :class:`~lsd.rl.config.RLConfig` (algorithms, zoo-derived defaults);
* :mod:`lsd.rl.train` — ``lsd rl train``: SB3 training with validation, checkpoints, resume;
* :mod:`lsd.rl.policy` — ``policy.safetensors`` + ``config.json``, loaded without unpickling;
* :mod:`lsd.rl.rollout` — one deterministic rollout per problem, scored as a planner's run;
* :mod:`lsd.rl.controllers` — ``controller:straight`` and ``controller:random``;
* :mod:`lsd.rl.evaluation` — the ``--rl`` rows and the ``rl-rollouts:λ`` sampler's inputs for ``lsd evaluate``.

Importing this package needs neither torch nor stable-baselines3 (training imports them).
"""
