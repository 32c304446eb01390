"""Cross-check of the Rust CARE solver (twr-control, `care::solve_care`) against
`scipy.linalg.solve_continuous_are`: P agrees to 1e-9 relative (Frobenius) on the Table 2-1
linearization, a double integrator and random well-conditioned problems.

The Rust side is the example `fmu/lib/control/examples/care_json.rs`, built once per session:
    cargo build --release -p twr-control --example care_json
`TWR_CARE_JSON` points at a prebuilt binary instead. A failed build or run fails the test.

    /tmp/twr-venv/bin/python -m pytest tests/test_care_scipy.py
"""

import subprocess

import numpy as np
import pytest
from scipy.linalg import solve_continuous_are

from twr_support import cargo_example


# Required agreement: ||P_rust - P_scipy||_F <= RTOL ||P_scipy||_F.
RTOL = 1e-9
SEED = 20240611
RANDOM_CASES = 20


def table_2_1():
    a = np.array([[0, 1, 0, 0], [0, 0, -0.347890, 0], [0, 0, 0, 1], [0, 0, 17.926669, 0]], dtype=float)
    b = np.array([[0.0], [0.133707], [0.0], [-1.946046]])
    return a, b, np.eye(4), np.eye(1)


def double_integrator():
    return np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]]), np.diag([4.0, 0.5]), np.array([[0.25]])


def random_cases(rng, count):
    """Random problems whose CARE is well conditioned, so that scipy itself is accurate to
    far better than RTOL: a margin of controllability, Q >= I, R >= I/2."""
    cases = []
    while len(cases) < count:
        n = int(rng.integers(1, 9))
        m = int(rng.integers(1, min(n, 3) + 1))
        a = rng.uniform(-3, 3, (n, n))
        b = rng.uniform(-2, 2, (n, m))
        ctrb = np.hstack([np.linalg.matrix_power(a / max(1.0, np.linalg.norm(a, 2)), k) @ b for k in range(n)])
        s = np.linalg.svd(ctrb, compute_uv=False)
        if s[-1] < 1e-2 * s[0]:
            continue
        c = rng.uniform(-1, 1, (n, n))
        l = rng.uniform(-1, 1, (m, m))
        cases.append((a, b, c.T @ c + np.eye(n), l @ l.T + 0.5 * np.eye(m)))
    return cases


def write_cases(path, cases):
    with open(path, "w") as f:
        for a, b, q, r in cases:
            f.write(f"{a.shape[0]} {b.shape[1]}\n")
            for matrix in (a, b, q, r):
                f.write(" ".join(repr(float(x)) for x in matrix.ravel()) + "\n")


def parse_output(text):
    """One entry per case: (P, sign iterations, polish steps, relative residual) or the error line."""
    lines = text.splitlines()
    results, i = [], 0
    while i < len(lines):
        fields = lines[i].split()
        if fields[0] == "error":
            results.append(lines[i])
            i += 1
            continue
        assert fields[0] == "ok", f"unexpected line {lines[i]!r}"
        n = int(fields[1])
        p = np.array([[float(x) for x in row.split()] for row in lines[i + 1 : i + 1 + n]])
        results.append((p, int(fields[2]), int(fields[3]), float(fields[4])))
        i += 1 + n
    return results


@pytest.fixture(scope="session")
def care_json():
    return cargo_example("twr-control", "care_json", "TWR_CARE_JSON")


def solve_in_rust(binary, cases, directory):
    path = directory / "cases.txt"
    write_cases(path, cases)
    run = subprocess.run([str(binary), str(path)], capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, f"care_json failed ({run.returncode}):\n{run.stdout}{run.stderr}"
    results = parse_output(run.stdout)
    assert len(results) == len(cases), f"{len(results)} results for {len(cases)} cases:\n{run.stdout}"
    return results


def relative_residual(a, b, q, r, p):
    g = b @ np.linalg.solve(r, b.T)
    terms = [a.T @ p, p @ a, p @ g @ p, q]
    return np.linalg.norm(terms[0] + terms[1] - terms[2] + terms[3]) / sum(np.linalg.norm(t) for t in terms)


def test_rust_care_agrees_with_scipy(care_json, tmp_path):
    cases = [table_2_1(), double_integrator(), *random_cases(np.random.default_rng(SEED), RANDOM_CASES)]
    results = solve_in_rust(care_json, cases, tmp_path)
    worst, report = 0.0, []
    for index, ((a, b, q, r), result) in enumerate(zip(cases, results)):
        assert not isinstance(result, str), f"case {index} (n={a.shape[0]}): {result}"
        p, iterations, polish, residual = result
        reference = solve_continuous_are(a, b, q, r)
        difference = np.linalg.norm(p - reference) / np.linalg.norm(reference)
        worst = max(worst, difference)
        report.append(f"case {index}: n={a.shape[0]} m={b.shape[1]} iterations={iterations}+{polish} "
                      f"residual={residual:.1e} difference={difference:.1e}")
        assert difference <= RTOL, f"case {index}: ||P - P_scipy||_F / ||P_scipy||_F = {difference:e}"
        assert np.array_equal(p, p.T), f"case {index}: P not symmetric"
        # The residual the binary reports, recomputed independently, and scipy's for scale.
        assert relative_residual(a, b, q, r, p) <= 1e-12, f"case {index}: residual"
        assert np.all(np.linalg.eigvals(a - b @ np.linalg.solve(r, b.T @ p)).real < 0), f"case {index}"
    print("\n".join(report))
    print(f"worst relative difference from scipy: {worst:e}")


def test_rust_care_rejects_an_unstabilizable_pair(care_json, tmp_path):
    # The mode at 2 is unstable and B does not reach it.
    case = (np.diag([1.0, 2.0]), np.array([[1.0], [0.0]]), np.eye(2), np.eye(1))
    (result,) = solve_in_rust(care_json, [case], tmp_path)
    assert isinstance(result, str) and "not stable" in result, result
