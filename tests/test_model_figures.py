"""The figure functions write real PNGs (the expensive step study itself is not run here)."""

import pytest

pytest.importorskip("matplotlib")

from analysis.model_figures import draw_step_study, draw_vehicle  # noqa: E402

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _assert_png(path, min_bytes):
    data = path.read_bytes()
    assert data[:8] == PNG_SIGNATURE
    assert len(data) > min_bytes


def test_draw_vehicle_writes_a_png(tmp_path):
    path = tmp_path / "vehicle.png"
    draw_vehicle(path)
    _assert_png(path, 20_000)


def test_draw_step_study_writes_a_png(tmp_path):
    rows = [{"dt_ms": dt, "position_m": 1e-6 * dt**4, "attitude_deg": 2e-6 * dt**4,
             "flap_deg": 5e-5 * dt**4, "rotor_speed_rad_s": 3e-6 * dt**4}
            for dt in (5.0, 10.0, 20.0)]
    path = tmp_path / "step_size.png"
    draw_step_study(path, rows)
    _assert_png(path, 10_000)
