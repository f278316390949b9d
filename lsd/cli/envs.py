"""List the registered environment ids with a one-line description."""

from __future__ import annotations

from lsd_envs.registration import describe_envs


def add_arguments(parser) -> None:
    pass


def run(args) -> int:
    rows = describe_envs()
    width = max(len(env_id) for env_id, _ in rows)
    for env_id, text in rows:
        print(f"{env_id:<{width}}  {text}")
    return 0
