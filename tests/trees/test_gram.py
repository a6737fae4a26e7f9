import numpy as np

from armrl.trees import gram


def test_batched_least_squares_matches_lstsq_including_rank_deficient_systems():
    rng = np.random.default_rng(0)
    systems = []
    for n in (2, 3, 10, 50):  # 2 and 3 rows: fewer than the 4 columns
        Z = np.column_stack([np.ones(n), rng.normal(size=(n, 3))])
        if n == 50:
            Z[:, 3] = 2 * Z[:, 1] - Z[:, 0]  # an exactly dependent column
        systems.append((Z, rng.normal(size=(n, 2))))
    G = np.stack([Z.T @ Z for Z, _ in systems], axis=-1)  # batch last
    g = np.stack([Z.T @ y for Z, y in systems], axis=-1)
    yy = np.stack([np.sum(y**2, axis=0) for _, y in systems], axis=-1)
    beta, sse = gram.solve(G, g, yy)
    for (Z, y), b, s in zip(systems, beta.transpose(2, 0, 1), sse.T, strict=True):
        fit = np.linalg.lstsq(Z, y, rcond=None)[0]
        np.testing.assert_allclose(Z @ b, Z @ fit, atol=1e-9)  # same fitted values
        np.testing.assert_allclose(s, np.sum((y - Z @ fit) ** 2, axis=0), atol=1e-9)
    np.testing.assert_allclose(gram.residual_sse(G, g, yy), sse)
