"""The docs/model.md §12 trend checks pass on rows that show the trends and fail on rows that
do not."""

from analysis.validation import check_trends

BETAS = [4.0 + 0.5 * k for k in range(11)]  # 4 .. 9


def _row(beta, wind, tether, z, mu, tension, regime="suspended"):
    return {"beta_deg": beta, "wind_m_s": wind, "tether_m": tether, "status": "converged",
            "z_ce_m": z, "x_ce_m": 500.0 + 0.6 * tether - 0.3 * z, "tension_n": tension,
            "mu_mean": mu, **{f"mu_{r}": mu for r in "ABDE"}, "lift_margin_n": 50.0,
            "tether_regime": regime}


def _paper_like(peak=7.0):
    rows = []
    for wind in (8.0, 10.0, 12.0):
        for tether in (500.0, 1000.0, 1500.0):
            for b in BETAS:
                top = peak - (wind - 10.0) / 2.0
                z = 0.9 * tether - 5.0 * (b - top) ** 2 + 30.0 * wind
                mu = 0.23 - 0.024 * (b - 4.5)
                rows.append(_row(b, wind, tether, z, mu, 50.0 * wind * b))
    return rows


def _by_line(checks):
    return {c.line: c for c in checks}


def test_every_trend_passes_on_paper_like_rows():
    checks = check_trends(_paper_like(), (8.0, 10.0, 12.0), (500.0, 1000.0, 1500.0))
    failed = [(c.line, c.numbers) for c in checks if not c.passed]
    assert not failed


def test_a_misplaced_peak_and_a_flat_tension_fail():
    rows = _paper_like(peak=8.5)
    for r in rows:
        if r["wind_m_s"] == 10.0:
            r["tension_n"] = 400.0
    checks = _by_line(check_trends(rows, (8.0, 10.0, 12.0), (500.0, 1000.0, 1500.0)))
    assert not checks["the maximum is near beta = 7 deg"].passed
    assert "8.5 deg" in checks["the maximum is near beta = 7 deg"].numbers
    assert not checks["tension rises with beta"].passed
    assert checks["mu at a given beta nearly unchanged by V_w"].passed


def test_a_missing_point_fails_its_line():
    rows = [r for r in _paper_like() if not (r["beta_deg"] == 7.0 and r["wind_m_s"] == 10.0
                                             and r["tether_m"] == 1000.0)]
    checks = _by_line(check_trends(rows, (8.0, 10.0, 12.0), (500.0, 1000.0, 1500.0)))
    assert not checks["mu ~ 0.17 at beta = 7 deg"].passed
