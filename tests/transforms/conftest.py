"""A factory of short real envs for the transform tests; every env it builds is closed after."""

import pytest

from pipeline.envs.stack import make_env
from pipeline.world.env_config import EnvConfig
from pipeline.world.robots import make_robot
from pipeline.world.sim import SimConfig

ROBOT = make_robot("a1")
SHORT = EnvConfig(sim=SimConfig(settle_time=0.05), episode_seconds=0.2)


@pytest.fixture
def env_factory():
    envs = []

    def build(config: EnvConfig = SHORT, **kwargs):
        env = make_env(ROBOT, config, **kwargs)
        envs.append(env)
        return env

    yield build
    for env in envs:
        env.close()
