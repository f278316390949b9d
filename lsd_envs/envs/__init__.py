"""The environments, one per file (``geometric``, ``narrow_gap``, ``narrow_passage``, ``maze``).

Shared machinery: :mod:`~lsd_envs.envs.base` (every env),
:mod:`~lsd_envs.envs.double_integrator` (the double-integrator worlds' envs) and
:mod:`~lsd_envs.envs.goal` (the wrapper that puts ``compute_reward`` on what
``gym.make`` returns). A new world is one world module in
:mod:`lsd_envs.worlds`, one env module here and one line in
:data:`lsd_envs.registration.ENVS` (and, for its problem files to load by
name, one line in :data:`lsd_envs.worlds.problem_io.DOUBLE_INTEGRATOR_WORLDS`).
"""
