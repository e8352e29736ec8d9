"""PPO for learned broadcast triggers, compiled end to end (the PureJaxRL recipe).

Environment (``auv_marl.functional``), base controller (a ``baselines.pure`` controller),
policy network and PPO update run in one ``jax.jit``-compiled ``lax.scan``: per update,
``n_steps`` vmapped steps of ``n_envs`` episodes (auto-reset inside the scan), generalized
advantage estimation (Schulman et al., "High-Dimensional Continuous Control Using
Generalized Advantage Estimation", eq. 16), then ``n_epochs`` passes of clipped-surrogate
minibatch updates (Schulman et al., "Proximal Policy Optimization Algorithms", eq. 7) with
Adam (Kingma & Ba, Algorithm 1). Nothing leaves the device between updates.

The policy is shared by all agents (parameter sharing): an MLP from one agent's observation
to the logits of its Discrete(2) transmit decision and a value head; each agent's own reward
(the scenario's team share decides how shared it is) and the team-level episode end drive
its advantages.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from auv_marl import functional
from auv_marl.baselines.pure import make_pure_controller


@dataclass(frozen=True)
class JaxPPOConfig:
    """One compiled PPO run (trigger mode)."""

    scenario: str = "training_small"
    base_controller: str = "formation_pd"
    n_envs: int = 64
    n_steps: int = 64  # steps per env and update
    n_updates: int = 50
    n_epochs: int = 4
    n_minibatches: int = 4
    learning_rate: float = 3e-4
    gamma: float = 0.97
    gae_lambda: float = 0.95
    clip_range: float = 0.2
    ent_coef: float = 0.01
    vf_coef: float = 0.5
    max_grad_norm: float = 0.5
    hidden: tuple = (64, 64)
    seed: int = 0
    key_impl: str = functional.KEY_IMPL

    def __post_init__(self) -> None:
        for name in ("n_envs", "n_steps", "n_updates", "n_epochs", "n_minibatches"):
            if getattr(self, name) < 1:
                raise ValueError(f"{name}: expected >= 1, got {getattr(self, name)}")
        if (self.n_envs * self.n_steps) % self.n_minibatches:
            raise ValueError(f"n_minibatches = {self.n_minibatches} must divide n_envs × "
                             f"n_steps = {self.n_envs * self.n_steps}")


class Rollout(NamedTuple):
    """Per step and env: what the update needs (agents on the last axis)."""

    obs: Any
    action: Any
    log_prob: Any
    value: Any
    reward: Any
    done: Any


def _init_mlp(key, sizes, jnp, jax):
    params = []
    for k, (n_in, n_out) in zip(jax.random.split(key, len(sizes) - 1), zip(sizes, sizes[1:])):
        scale = jnp.sqrt(2.0 / n_in)
        params.append((scale * jax.random.normal(k, (n_in, n_out)), jnp.zeros(n_out)))
    return params


def _mlp(params, x, jnp):
    for w, b in params[:-1]:
        x = jnp.tanh(x @ w + b)
    w, b = params[-1]
    return x @ w + b


def init_network(config: JaxPPOConfig, obs_dim: int, key):
    """``{"pi": MLP obs -> 2 logits, "v": MLP obs -> value}`` parameters."""
    jax, jnp = functional.jax_namespace()
    k_pi, k_v = jax.random.split(key)
    sizes = (obs_dim, *config.hidden)
    pi = _init_mlp(k_pi, (*sizes, 2), jnp, jax)
    pi[-1] = (pi[-1][0] * 0.01, pi[-1][1])  # near-uniform first policy
    return {"pi": pi, "v": _init_mlp(k_v, (*sizes, 1), jnp, jax)}


def make_train(config: JaxPPOConfig):
    """``train(key) -> (network params, per-update mean reward)``, pure (jit it)."""
    jax, jnp = functional.jax_namespace()
    spec = functional.build(config.scenario)
    controller = make_pure_controller(config.base_controller)
    n_agents = spec.n_followers
    batch = config.n_envs * config.n_steps

    def policy(params, obs):
        logits = _mlp(params["pi"], obs, jnp)
        return logits, _mlp(params["v"], obs, jnp)[..., 0]

    def reset(key):
        state, obs = functional.reset(spec, key)
        return state, controller.init(spec, state, jnp), obs

    def env_step(state, policy_state, obs, transmit, key):
        k_control, k_step, k_reset = jax.random.split(key, 3)
        controls, _, policy_state = controller.act(spec, state, policy_state, k_control, jnp)
        state, obs, reward, terminated, truncated, _ = functional.step_controls(
            spec, state, controls, transmit, k_step)
        done = terminated | truncated
        state, obs = functional.auto_reset(spec, state, obs, done, k_reset)
        fresh = controller.init(spec, state, jnp)
        policy_state = jax.tree_util.tree_map(lambda a, b: jnp.where(done, a, b), fresh,
                                              policy_state)
        return state, policy_state, obs, reward, done

    def rollout(params, env, key):
        def one(carry, step_key):
            state, policy_state, obs = carry
            k_act, k_env = jax.random.split(step_key)
            logits, value = policy(params, obs)
            action = jax.random.categorical(k_act, logits)
            log_prob = jax.nn.log_softmax(logits)[..., 1] * action + \
                jax.nn.log_softmax(logits)[..., 0] * (1 - action)
            keys = jax.random.split(k_env, config.n_envs)
            state, policy_state, next_obs, reward, done = jax.vmap(env_step)(
                state, policy_state, obs, action.astype(bool), keys)
            step = Rollout(obs, action, log_prob, value, reward,
                           jnp.broadcast_to(done[:, None], reward.shape))
            return (state, policy_state, next_obs), step

        return jax.lax.scan(one, env, jax.random.split(key, config.n_steps))

    def advantages(steps: Rollout, last_value):
        def back(carry, step):
            gae, next_value = carry
            not_done = 1.0 - step.done
            delta = step.reward + config.gamma * next_value * not_done - step.value
            gae = delta + config.gamma * config.gae_lambda * not_done * gae
            return (gae, step.value), gae

        _, adv = jax.lax.scan(back, (jnp.zeros_like(last_value), last_value), steps,
                              reverse=True)
        return adv, adv + steps.value

    def loss(params, obs, action, old_log_prob, adv, target):
        logits, value = policy(params, obs)
        log_probs = jax.nn.log_softmax(logits)
        log_prob = jnp.where(action == 1, log_probs[..., 1], log_probs[..., 0])
        ratio = jnp.exp(log_prob - old_log_prob)
        adv = (adv - adv.mean()) / (adv.std() + 1e-8)
        surrogate = jnp.minimum(ratio * adv, jnp.clip(ratio, 1 - config.clip_range,
                                                      1 + config.clip_range) * adv)
        entropy = -jnp.sum(jnp.exp(log_probs) * log_probs, axis=-1)
        value_loss = 0.5 * jnp.mean((value - target) ** 2)
        return -surrogate.mean() + config.vf_coef * value_loss - config.ent_coef * entropy.mean()

    def adam(params, grads, moments, count):
        b1, b2, eps = 0.9, 0.999, 1e-8
        norm = jnp.sqrt(sum(jnp.sum(g * g) for g in jax.tree_util.tree_leaves(grads)))
        grads = jax.tree_util.tree_map(
            lambda g: g * jnp.minimum(1.0, config.max_grad_norm / (norm + 1e-12)), grads)
        m, v = moments
        m = jax.tree_util.tree_map(lambda a, g: b1 * a + (1 - b1) * g, m, grads)
        v = jax.tree_util.tree_map(lambda a, g: b2 * a + (1 - b2) * g * g, v, grads)
        count = count + 1
        step = config.learning_rate * jnp.sqrt(1 - b2**count) / (1 - b1**count)
        params = jax.tree_util.tree_map(lambda p, a, b: p - step * a / (jnp.sqrt(b) + eps),
                                        params, m, v)
        return params, (m, v), count

    def update(carry, key):
        params, moments, count, env = carry
        k_roll, k_perm = jax.random.split(key)
        env, steps = rollout(params, env, k_roll)
        _, last_value = policy(params, env[2])
        adv, target = advantages(steps, last_value)
        flat = lambda x: x.reshape((batch * n_agents,) + x.shape[3:])  # noqa: E731
        data = (flat(steps.obs), flat(steps.action), flat(steps.log_prob), flat(adv),
                flat(target))

        def epoch(carry, perm_key):
            params, moments, count = carry
            order = jax.random.permutation(perm_key, batch * n_agents)
            shards = [x[order].reshape((config.n_minibatches, -1) + x.shape[1:])
                      for x in data]

            def minibatch(carry, mb):
                params, moments, count = carry
                grads = jax.grad(loss)(params, *mb)
                return adam(params, grads, moments, count), None

            carry, _ = jax.lax.scan(minibatch, (params, moments, count), tuple(shards))
            return carry, None

        (params, moments, count), _ = jax.lax.scan(
            epoch, (params, moments, count), jax.random.split(k_perm, config.n_epochs))
        return (params, moments, count, env), steps.reward.mean()

    def train(key):
        k_net, k_env, k_train = jax.random.split(key, 3)
        params = init_network(config, spec.obs_dim, k_net)
        zeros = jax.tree_util.tree_map(jnp.zeros_like, params)
        env = jax.vmap(reset)(jax.random.split(k_env, config.n_envs))
        carry = (params, (zeros, zeros), jnp.asarray(0), env)
        (params, _, _, _), rewards = jax.lax.scan(
            update, carry, jax.random.split(k_train, config.n_updates))
        return params, rewards

    return train


def run(config: JaxPPOConfig) -> dict[str, Any]:
    """Compile and run ``config`` twice (the second run is timed): the throughput figures."""
    jax, _ = functional.jax_namespace()
    train = jax.jit(make_train(config))
    key = functional.prng_key(config.seed, config.key_impl)
    start = time.perf_counter()
    params, rewards = jax.block_until_ready(train(key))
    first = time.perf_counter() - start
    start = time.perf_counter()
    params, rewards = jax.block_until_ready(train(key))
    seconds = time.perf_counter() - start
    n_agents = functional.build(config.scenario).n_followers
    env_steps = config.n_updates * config.n_steps * config.n_envs
    rewards = np.asarray(rewards)
    return {
        "params": params,
        "mean_reward_per_update": rewards,
        "compile_and_first_run_s": first,
        "run_s": seconds,
        "env_steps_per_s": env_steps / seconds,
        "agent_steps_per_s": env_steps * n_agents / seconds,
    }


__all__ = ["JaxPPOConfig", "init_network", "make_train", "run"]
