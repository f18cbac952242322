"""Seconds per Gibbs sweep of the spatial-concept sampler (`make bench-concepts`).

N = 1,000 / 10,000 / 100,000 synthetic steps, L = 50 concepts, 80 object classes (about 5 detections a
step, fractional weights), 20 word tokens on 10 % of the steps. The vectorised sweep
(`sceneman_cli.concepts.gibbs.sweep`) runs next to a plain per-step Python loop of the same sweep, written
here only: the same parameter draws, sufficient statistics accumulated step by step, and each step's
concept drawn from its own L-vector of log probabilities (numpy over the L concepts, the stronger form of
the reference code's double loop). Before timing, both compute the assignment probabilities of one state
and must agree to 1e-9.
"""

from __future__ import annotations

import statistics
import sys
import time

import numpy as np
import scipy.sparse as sp

from sceneman_cli.concepts import gibbs

L, CLASSES, TOKENS = 50, 80, 20


def synthetic(n: int, seed: int = 0) -> tuple[gibbs.Data, gibbs.State, gibbs.Priors]:
    rng = np.random.default_rng(seed)
    theta = rng.uniform(-np.pi, np.pi, n)
    position = np.column_stack(
        [rng.uniform(-5, 5, n), rng.uniform(-3.5, 3.5, n), np.sin(theta), np.cos(theta)]
    )
    rows = np.repeat(np.arange(n), 5)
    objects = sp.csr_matrix(
        (rng.uniform(0.1, 1.0, 5 * n), (rows, rng.integers(0, CLASSES, 5 * n))), shape=(n, CLASSES)
    )
    named = np.flatnonzero(rng.random(n) < 0.1)
    w_rows = np.repeat(named, 4)
    words = sp.csr_matrix(
        (np.ones(len(w_rows)), (w_rows, rng.integers(0, TOKENS, len(w_rows)))), shape=(n, TOKENS)
    )
    data = gibbs.Data(position=position, missing=np.zeros(n, bool), objects=objects, words=words)
    priors = gibbs.Priors(alpha=0.1, beta=0.1, gamma=10.0, kappa0=1.0, nu0=15.0, psi0=np.eye(4) * 0.05,
                          mu0=np.zeros(4))  # fmt: skip
    state = gibbs.State(assign=rng.integers(0, L, n), log_sticks=np.zeros(L), log_pi=np.zeros(L),
                        mean=np.zeros((L, 4)), cov=np.tile(np.eye(4), (L, 1, 1)), log_phi=None,
                        log_eta=None)  # fmt: skip
    gibbs.sample_parameters(rng, data, state, priors)
    return data, state, priors


def loop_log_probs(data: gibbs.Data, state: gibbs.State, t: int, precision, log_det, obj, wrd) -> np.ndarray:
    diff = data.position[t] - state.mean
    quad = np.einsum("li,lij,lj->l", diff, precision, diff)
    log_p = state.log_pi - 0.5 * (quad + log_det + 4 * np.log(2 * np.pi))
    start, end = obj.indptr[t], obj.indptr[t + 1]
    log_p += state.log_phi[:, obj.indices[start:end]] @ obj.data[start:end]
    start, end = wrd.indptr[t], wrd.indptr[t + 1]
    log_p += state.log_eta[:, wrd.indices[start:end]] @ wrd.data[start:end]
    return log_p


def loop_sweep(rng: np.random.Generator, data: gibbs.Data, state: gibbs.State, priors: gibbs.Priors) -> None:
    """The same sweep, one step at a time."""
    obj, wrd = data.objects, data.words
    counts = np.zeros(L)
    sum_x, sum_xx = np.zeros((L, 4)), np.zeros((L, 4, 4))
    obj_counts, word_counts = np.zeros((L, CLASSES)), np.zeros((L, TOKENS))
    for t in range(data.n):
        c = state.assign[t]
        x = data.position[t]
        counts[c] += 1
        sum_x[c] += x
        sum_xx[c] += np.outer(x, x)
        obj_counts[c, obj.indices[obj.indptr[t] : obj.indptr[t + 1]]] += obj.data[
            obj.indptr[t] : obj.indptr[t + 1]
        ]
        word_counts[c, wrd.indices[wrd.indptr[t] : wrd.indptr[t + 1]]] += wrd.data[
            wrd.indptr[t] : wrd.indptr[t + 1]
        ]
    state.log_sticks, state.log_pi = gibbs.sample_sticks(rng, counts, priors.gamma)
    kappa_n, nu_n, mu_n, psi_n = gibbs.niw_posterior(counts, sum_x, sum_xx, priors)
    for k in range(L):
        state.cov[k] = gibbs.sample_inverse_wishart(rng, psi_n[k : k + 1], nu_n[k : k + 1])[0]
        state.mean[k] = rng.multivariate_normal(mu_n[k], state.cov[k] / kappa_n[k])
    state.log_phi = gibbs.log_dirichlet_sample(rng, priors.alpha + obj_counts)
    state.log_eta = gibbs.log_dirichlet_sample(rng, priors.beta + word_counts)
    precision = np.linalg.inv(state.cov)
    log_det = np.linalg.slogdet(state.cov)[1]
    for t in range(data.n):
        log_p = loop_log_probs(data, state, t, precision, log_det, obj, wrd)
        p = np.exp(log_p - log_p.max())
        state.assign[t] = min(int(np.searchsorted(np.cumsum(p), rng.random() * p.sum())), L - 1)


def seconds_per_sweep(fn, data, state, priors, sweeps: int) -> float:
    rng = np.random.default_rng(1)
    times = []
    for _ in range(sweeps):
        start = time.perf_counter()
        fn(rng, data, state, priors)
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> None:
    sizes = [int(a) for a in sys.argv[1:]] or [1_000, 10_000, 100_000]
    data, state, priors = synthetic(500)
    precision, log_det = np.linalg.inv(state.cov), np.linalg.slogdet(state.cov)[1]
    loop = np.array(
        [loop_log_probs(data, state, t, precision, log_det, data.objects, data.words) for t in range(500)]
    )
    assert np.allclose(loop, gibbs.assignment_log_probs(data, state), atol=1e-9), "the two sweeps disagree"
    print("| N | vectorised (s/sweep) | per-step loop (s/sweep) | ratio | vectorised µs/step |")
    print("|---|---|---|---|---|")
    for n in sizes:
        data, state, priors = synthetic(n)
        fast = seconds_per_sweep(gibbs.sweep, data, state, priors, 5 if n <= 10_000 else 3)
        data, state, priors = synthetic(n)
        slow = seconds_per_sweep(loop_sweep, data, state, priors, 3 if n <= 10_000 else 1)
        print(f"| {n:,} | {fast:.4f} | {slow:.3f} | {slow / fast:.0f}× | {1e6 * fast / n:.1f} |", flush=True)


if __name__ == "__main__":
    main()
