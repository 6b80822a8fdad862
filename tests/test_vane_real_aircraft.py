"""The instruments of a light aircraft (issue 19): one angle-of-attack vane on the left side
of the forward fuselage, with cross-coupling to sideslip and a lag of its own, no sideslip vane,
no heading, an AHRS recorded at 10 Hz without a clock column (the row number is the time),
accelerometers that record load factors (the normal one as the increment n_z - 1), air data
in knots and feet. The recording comes from the 6-DOF simulator (its vane lag integrated on
the true flight), then `calibrate` must recover the truth within its std and `diagnose` must
name the installation effects."""

import json
import subprocess
import sys

import numpy as np
import pytest

from flowangles.simulation.config import SimulationConfig
from flowangles.simulation.io import write_simulation
from flowangles.simulation.sensors import SensorEffects
from flowangles.simulation.simulator import build_campaign
from flyby.io.flightdata import read_flight_data

G = 9.80665
VANE = (4.5, -1.4, 0.3)          # left side of the forward fuselage [m]
TRUTH = {"f_alpha": 1.06, "bias_alpha": 0.008, "c_alpha_beta": 0.22, "lag_alpha": 0.12,
         "bias_p": 1.0e-3, "bias_q": -2.0e-3, "bias_r": 1.5e-3, "bias_ax": 0.03,
         "bias_az": 0.04}
ESTIMATE = ("f_alpha", "bias_alpha", "c_alpha_beta", "lag_alpha", "bias_ax", "bias_ay",
            "bias_az", "bias_p", "bias_q", "bias_r")
# recorder column -> the contract channel in the recorder's convention
COLUMNS = {"NX": lambda c: c["ax"] / G, "NY": lambda c: c["ay"] / G,
           "DNZ": lambda c: -c["az"] / G - 1.0,
           "P": lambda c: np.degrees(c["p"]), "Q": lambda c: np.degrees(c["q"]),
           "R": lambda c: np.degrees(c["r"]), "ROLL": lambda c: np.degrees(c["phi"]),
           "PITCH": lambda c: np.degrees(c["theta"]), "TAS": lambda c: c["vtas"] / 0.514444,
           "ALT": lambda c: c["h"] / 0.3048, "AOA": lambda c: np.degrees(c["alpha"])}
CHANNELS = '''[channels]
t = { rate_hz = 10 }
ax = { column = "NX", convention = "load_factor" }
ay = { column = "NY", convention = "load_factor" }
az = { column = "DNZ", convention = "load_factor_increment" }
p = { column = "P", unit = "deg/s" }
q = { column = "Q", unit = "deg/s" }
r = { column = "R", unit = "deg/s" }
phi = { column = "ROLL", unit = "deg" }
theta = { column = "PITCH", unit = "deg" }
vtas = { column = "TAS", unit = "kt" }
h = { column = "ALT", unit = "ft" }
alpha = { column = "AOA", unit = "deg" }
'''


def light_aircraft_campaign(out, seed: int, n_dynamic: int = 2, rate_hz: float = 10.0,
                            truth=None, vane=VANE):
    """Simulate and write the recorder's files: no t, beta, psi; load factors; kt, ft, deg
    (`truth` overrides of :data:`TRUTH`, `vane` the vane's position [m])."""
    truth = {**TRUTH, **dict(truth or {})}
    eff = SensorEffects(vanes="replace", probe_position=vane, vane_f_alpha=truth["f_alpha"],
                        vane_bias_alpha=truth["bias_alpha"],
                        vane_c_alpha_beta=truth["c_alpha_beta"],
                        lag_vane_alpha=truth["lag_alpha"],
                        bias_gyro=(truth["bias_p"], truth["bias_q"], truth["bias_r"]))
    cfg = SimulationConfig(seed=seed, effects=eff, rate_hz=rate_hz, small=True,
                           n_dynamic=n_dynamic)
    write_simulation(out / "sim", build_campaign(cfg), photos=False)
    folder = out / "campaign"
    folder.mkdir()
    names = [f"dyn_{k + 1:02d}" for k in range(n_dynamic)] + ["ssl_01"]
    toml = (f'[campaign]\nname = "light aircraft, seed {seed}"\n[aircraft]\n'
            f"probe_position_m = {list(vane)}\nimu_position_m = [0.3, 0.0, 0.1]\n"
            + CHANNELS.replace("rate_hz = 10", f"rate_hz = {rate_hz:g}"))
    for n in names:
        ch = read_flight_data(out / "sim" / "campaign" / f"{n}.csv").channels
        data = np.stack([f(ch) for f in COLUMNS.values()], axis=1)
        np.savetxt(folder / f"{n}.csv", data, delimiter=",", header=",".join(COLUMNS),
                   comments="", fmt="%.6f")
        kind = "sideslip" if n.startswith("ssl") else "dynamic"
        toml += f'[[maneuver]]\nfile = "{n}.csv"\nkind = "{kind}"\n'
    (folder / "campaign.toml").write_text(toml)
    return folder


@pytest.fixture(scope="module")
def campaign(tmp_path_factory):
    return light_aircraft_campaign(tmp_path_factory.mktemp("light"), seed=41)


def _run(command, folder, out, *extra):
    proc = subprocess.run([sys.executable, "-m", "flowangles", command, str(folder), "--out",
                           str(out), "--no-figures", *extra], capture_output=True, text=True)
    name = {"calibrate": "estimates.json", "diagnose": "diagnosis.json"}[command]
    doc = json.loads((out / name).read_text()) if (out / name).exists() else None
    return proc, doc


def test_files_are_the_recorders(campaign):
    head = (campaign / "dyn_01.csv").read_text().splitlines()[0]
    assert head == ",".join(COLUMNS) and "t" not in head.split(",")


def test_calibrate_recovers_the_installation_truth(campaign, tmp_path):
    proc, doc = _run("calibrate", campaign, tmp_path, "--quiet", "--estimate",
                     ",".join(ESTIMATE))
    assert proc.returncode == 0, proc.stderr
    par = doc["parameters"]
    assert par["c_alpha_beta"]["unit"] == "-" and par["lag_alpha"]["unit"] == "s"
    z = {k: (par[k]["value"] - v) / par[k]["std"] for k, v in TRUTH.items()}
    assert all(abs(v) < 3.5 for v in z.values()), z
    assert abs(par["lag_alpha"]["value"] - TRUTH["lag_alpha"]) < 0.01
    # no heading: said on the console and in estimates.json, with what remains
    obs = {n["term"]: n for n in doc["observability"]}
    assert obs["psi0"]["status"] == "unobservable"
    assert obs["bias_r"]["status"] == "reduced" and obs["bias_r"]["std"] == par["bias_r"]["std"]
    assert "cross-coupling" in obs["v0"]["through"]
    assert "observability: psi0: unobservable" in proc.stdout


def test_diagnose_names_the_installation_effects(campaign, tmp_path):
    proc, doc = _run("diagnose", campaign, tmp_path)
    assert proc.returncode == 0, proc.stderr
    found = {(f["effect"], f["channel"]): f for f in doc["findings"]}
    cc = found[("cross_coupling", "alpha")]
    assert abs(cc["value"] - TRUTH["c_alpha_beta"]) < 3.5 * cc["std"] + 0.02, cc
    lag = found[("sensor_lag", "alpha")]
    assert abs(lag["value"] - TRUTH["lag_alpha"]) < 0.015, lag
    assert ("time_delay", "alpha") not in found
    assert "cross-coupling" in cc["explanation"]
    obs = {n["term"]: n["status"] for n in doc["observability"]}
    assert obs["psi0"] == "unobservable" and obs["bias_r"] == "reduced"
    assert "observability: psi0: unobservable" in proc.stdout
