import subprocess
import sys


def run_fresh(code: str) -> str:
    """Run ``code`` in a new interpreter, so nothing this test session imported can help it."""
    return subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True).stdout


def test_lerobot_plugin_discovery_imports_the_package_and_registers_the_envs():
    out = run_fresh(
        "import gymnasium as gym\n"
        "from lerobot.utils.import_utils import register_third_party_plugins\n"
        "register_third_party_plugins()\n"
        "print('meanfuser/Highway-v0' in gym.registry)\n"
    )
    assert out.strip() == "True"


def test_gymnasium_module_prefix_makes_an_env_without_a_prior_import():
    out = run_fresh(
        "import gymnasium as gym\n"
        "env = gym.make('meanfuser_policy.envs:meanfuser/Merge-v0')\n"
        "print(env.unwrapped.scenario)\n"
    )
    assert out.strip() == "merge"
