"""Registration of SAC in the algorithm registry."""

from motorsynergy.rl.registry import Algorithm, register
from motorsynergy.rl.sac.config import SACConfig
from motorsynergy.rl.sac.update import init_state, make_explore, make_policy_apply, make_update

SAC = register(Algorithm(name="sac", config_type=SACConfig, init_state=init_state, make_update=make_update,
                         make_explore=make_explore, make_policy_apply=make_policy_apply))
