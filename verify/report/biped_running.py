"""The BIPED running report (Takenaka Sec. 5, Figs. 12-14): both speeds, four motions.

    python -m verify.report.biped_running --gait build/gait --runs build/runs --out build/report [--km "100 50"]

For each run (build/gait/<run>.csv, the loop output build/runs/<p>/<run>_loop.csv
of sim_biped_run): both compiled loops (look-ahead: <run>_loop.csv, the paper's:
<run>_loop_paper.csv) are checked against the reference loops
(verify/reference/biped_running.py, numpy, no derive/), then every motion's
ground reaction is recomputed from its poses alone with the reference full
model, and the paper's statements are measured: the moment about the target
ZMP (RMS, peak over the steady steps), the horizontal force against its range,
flight (force, moment, CoG parabola, angular momentum about the CoG), the
ripple of the FB stage and what a lower K_M trades.  Writes
biped_running_<run>_fig12.png, _fig13.png, _fig14.png, _strip.png and
biped_running_summary.md.  Exit 1 if a check (not a paper comparison) fails.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..reference import biped_running as RR  # noqa: E402

MOTIONS = ("b0", "a0", "a1", "a2")
LABEL = {"b0": "beta_0", "a0": "alpha_0", "a1": "alpha_1", "a2": "alpha_2", "p0": "alpha_0 (plain (23))"}
STYLE = {"b0": ("0.55", "--"), "a0": ("tab:blue", "-"), "a1": ("tab:orange", "-"), "a2": ("k", "-")}
TOL_LOOP = {"double": 1e-7, "float": None}


def steady(h: dict) -> slice:
    """The steady steps: all but the first two (the loop's stages settle) and the last."""
    N, S = int(h["n_step"]), int(h["steps"])
    return slice(2 * N, (S - 1) * N)


def motion_pose(gait: dict, run: dict, m: str):
    if m in ("b0", "p0"):
        return gait[f"{m}_x_body"], gait[f"{m}_z_body"], gait[f"{m}_theta_body"]
    return run[f"{m}_x_body"], run[f"{m}_z_body"], run[f"{m}_theta_body"]


def flight_phases(F_z) -> list[tuple[int, int]]:
    """Index ranges [i, j) of the samples with F_z == 0 (each flight, touch-down sample included)."""
    air = np.asarray(F_z) <= 0.0
    out, i = [], 0
    while i < len(air):
        if air[i]:
            j = i
            while j < len(air) and air[j]:
                j += 1
            out.append((i, j))
            i = j
        else:
            i += 1
    return out


def metrics(h, gait, run, m, central=True):
    x, z, th = motion_pose(gait, run, m)
    F, Fz, M = RR.motion_reaction(h, gait, x, z, th, central=central)
    st = steady(h)
    mg = float(h["m_total"]) * float(h["g"])
    exc = np.maximum(np.maximum(F - run["F_max"], run["F_min"] - F), 0.0)
    fl = (gait["F_z"] <= 0.0)[st]
    return dict(F=F, M=M, rms=RR.rms(M[st]), peak=float(np.max(np.abs(M[st]))),
                exc=float(np.max(exc[st])), frac=float(np.mean(exc[st] > 0.01 * mg)),
                frac_any=float(np.mean(exc[st] > 1e-6 * mg)),
                flight_F=float(np.max(np.abs(F[st][fl]))), flight_M=float(np.max(np.abs(M[st][fl]))),
                rms_F_flight=RR.rms(F[st][fl]))


def flight_physics(h, gait, run, m="a2"):
    """Per flight (steady steps): CoG residual from a parabola with z'' = -g (x linear), and the
    spread of the angular momentum about the CoG (central differences, interior samples)."""
    rb = RR.Robot.from_header(h)
    x, z, th = motion_pose(gait, run, m)
    f0, f1 = RR.feet(gait)
    X, Z, T = RR.links(rb, (x, z, th), f0, f1)
    xc, zc = RR.cog(rb, X, Z)
    L = RR.angular_momentum_about_cog(rb, X, Z, T, float(h["dt"]))
    st = steady(h)
    g, dt = float(h["g"]), float(h["dt"])
    res_x = res_z = dL = 0.0
    L_scale = float(np.max(np.abs(L[st])))
    for i, j in flight_phases(gait["F_z"]):
        if i < st.start or j > st.stop or j - i < 5:
            continue
        # interior of the flight: its first and last samples touch the stance (backward/central stencils)
        t = gait["t"][i + 1:j - 1]
        A = np.column_stack([np.ones_like(t), t])
        cx = np.linalg.lstsq(A, xc[i + 1:j - 1], rcond=None)[0]
        cz = np.linalg.lstsq(A, zc[i + 1:j - 1] + 0.5 * g * t * t, rcond=None)[0]
        res_x = max(res_x, float(np.max(np.abs(A @ cx - xc[i + 1:j - 1]))))
        res_z = max(res_z, float(np.max(np.abs(A @ cz - 0.5 * g * t * t - zc[i + 1:j - 1]))))
        Lf = L[i + 1:j - 1]
        dL = max(dL, float(np.max(Lf) - np.min(Lf)))
    return dict(res_x=res_x, res_z=res_z, dL=dL, L_scale=L_scale, dt=dt)


def ripple(h, M, lo_hz=20.0):
    """Frequency and amplitude of the strongest component above lo_hz of M over the steady steps."""
    st = steady(h)
    x = np.asarray(M[st]) - np.mean(M[st])
    dt = float(h["dt"])
    spec = np.fft.rfft(x * np.hanning(len(x)))
    f = np.fft.rfftfreq(len(x), dt)
    amp = 2.0 * np.abs(spec) / np.sum(np.hanning(len(x)))
    sel = f >= lo_hz
    k = int(np.argmax(amp[sel]))
    hf = np.sqrt(np.sum(np.abs(spec[sel]) ** 2) / np.sum(np.abs(spec) ** 2)) * RR.rms(x)
    return float(f[sel][k]), float(amp[sel][k]), float(hf)


def lowpass_rms(h, M, cut_hz=10.0):
    st = steady(h)
    x = np.asarray(M[st])
    spec = np.fft.rfft(x)
    f = np.fft.rfftfreq(len(x), float(h["dt"]))
    spec[f > cut_hz] = 0.0
    return RR.rms(np.fft.irfft(spec, len(x)))


# --- figures ---------------------------------------------------------------------------------
def _window(h):
    N = int(h["n_step"])
    return slice(4 * N, 6 * N)


def _shade(ax, gait, sl):
    t = gait["t"]
    for i, j in flight_phases(gait["F_z"]):
        if i >= sl.start and j <= sl.stop:
            ax.axvspan(t[i], t[min(j, len(t) - 1)], color="0.92", lw=0)


def fig12_13(name, h, gait, run, mets, out: Path, what: str, paper=None):
    """The four motions (central differences); `paper`: the paper's loop's metrics, drawn thin for alpha_1, alpha_2."""
    sl = _window(h)
    t = gait["t"][sl]
    fig, axs = plt.subplots(4, 1, figsize=(8, 8), sharex=True)
    lo, hi = (run["M_min"], run["M_max"]) if what == "M" else (run["F_min"], run["F_max"])
    for ax, m in zip(axs, MOTIONS):
        _shade(ax, gait, sl)
        ax.fill_between(t, lo[sl], hi[sl], color="tab:green", alpha=0.15, lw=0, label="allowed range")
        if paper is not None and m in ("a1", "a2"):
            ax.plot(t, paper[m][what][sl], color="tab:red", lw=0.7, alpha=0.7, label=f"{LABEL[m]}, paper's loop")
        ax.plot(t, mets[m][what][sl], color=STYLE[m][0], ls=STYLE[m][1], lw=1.2, label=LABEL[m])
        ax.axhline(0.0, color="0.6", lw=0.5)
        ax.set_ylabel("N m" if what == "M" else "N")
        ax.legend(loc="upper right", fontsize=8)
    axs[-1].set_xlabel("t [s] (grey: flight)")
    title = "Ground reaction moment about the target ZMP" if what == "M" else "Horizontal ground reaction force"
    axs[0].set_title(f"{title}, {h['speed'] * 3.6:.0f} km/h (full model, from the poses, central differences)",
                     fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)


def fig14(name, h, gait, run, out: Path):
    sl = _window(h)
    t = gait["t"][sl]
    fig, axs = plt.subplots(4, 1, figsize=(8, 9), sharex=True)
    x0 = gait["b0_x_body"][sl] - float(h["speed"]) * t
    x2 = run["a2_x_body"][sl] - float(h["speed"]) * t
    ax = axs[0]
    ax.plot(t, x0, "--", color="tab:blue", label="x_body beta_0 - v t")
    ax.plot(t, x2, "-", color="tab:blue", label="x_body alpha_2 - v t")
    ax.set_ylabel("m")
    ax2 = ax.twinx()
    ax2.plot(t, gait["b0_theta_body"][sl], "--", color="tab:red", label="theta_body beta_0")
    ax2.plot(t, run["a2_theta_body"][sl], "-", color="tab:red", label="theta_body alpha_2")
    ax2.set_ylabel("rad")
    ax.legend(loc="upper left", fontsize=7)
    ax2.legend(loc="upper right", fontsize=7)
    rows = [("alpha_0 - beta_0 (constraints 1-3)", gait["a0_x_body"] - gait["b0_x_body"],
             gait["a0_theta_body"] - gait["b0_theta_body"]),
            ("FF stage: x_pend, theta_wheel", run["ff_x_pend"], run["ff_theta_wheel"]),
            ("FB stage: x_pend, theta_wheel", run["fb_x_pend"], run["fb_theta_wheel"])]
    for ax, (lab, xv, tv) in zip(axs[1:], rows):
        _shade(ax, gait, sl)
        ax.plot(t, xv[sl], color="tab:blue", label="x [m]")
        ax.set_ylabel("m")
        ax2 = ax.twinx()
        ax2.plot(t, tv[sl], color="tab:red", label="theta [rad]")
        ax2.set_ylabel("rad")
        ax.set_title(lab, fontsize=9)
        ax.legend(loc="upper left", fontsize=7)
        ax2.legend(loc="upper right", fontsize=7)
    axs[0].set_title(f"Body and compensation models, {h['speed'] * 3.6:.0f} km/h (Fig. 14)")
    axs[-1].set_xlabel("t [s]")
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)


def strip(name, h, gait, run, out: Path):
    """Stick figures of one alpha_2 step, every 4th sample, shifted by v t to stay in view."""
    rb = RR.Robot.from_header(h)
    N = int(h["n_step"])
    ks = range(4 * N, 5 * N + 1, 4)
    fig, ax = plt.subplots(figsize=(11, 3.2))
    for n, k in enumerate(ks):
        dx = n * 0.35 - run["a2_x_body"][k]
        xb, zb, tb = run["a2_x_body"][k], run["a2_z_body"][k], run["a2_theta_body"][k]
        col = "0.5" if gait["F_z"][k] <= 0 else "k"
        ax.plot([xb + dx, xb + dx + 0.45 * np.sin(tb)], [zb, zb + 0.45 * np.cos(tb)], color=col, lw=2.5)
        for leg in (0, 1):
            xf, zf = gait[f"foot{leg}_x"][k], gait[f"foot{leg}_z"][k]
            tf = gait[f"foot{leg}_theta"][k]
            ddx, ddz = xf - xb, zf - zb
            D = np.hypot(ddx, ddz)
            a = (rb.l_thigh ** 2 - rb.l_shank ** 2 + D * D) / (2 * D)
            hh = np.sqrt(max(rb.l_thigh ** 2 - a * a, 0.0))
            ex, ez = ddx / D, ddz / D
            kx, kz = xb + a * ex - hh * ez, zb + a * ez + hh * ex
            c = "tab:blue" if leg == 0 else "tab:red"
            ax.plot([xb + dx, kx + dx, xf + dx], [zb, kz, zf], color=c, lw=1.5)
            toe = (xf + dx + rb.toe * np.cos(tf), zf - rb.sole - rb.toe * np.sin(tf))
            heel = (xf + dx + rb.heel * np.cos(tf), zf - rb.sole - rb.heel * np.sin(tf))
            ax.plot([heel[0], toe[0]], [heel[1], toe[1]], color=c, lw=1.5)
        ax.plot(gait["x_zmp"][k] + dx, 0.0, "^", color="tab:green", ms=4)
    ax.axhline(0.0, color="0.4", lw=0.8)
    ax.set_aspect("equal")
    ax.set_yticks([0, 0.5, 1.0])
    ax.set_xticks([])
    ax.set_title(f"alpha_2, one step at {h['speed'] * 3.6:.0f} km/h, every {4 * float(h['dt']) * 1000:.0f} ms "
                 "(spaced out; grey torso: flight; green: target ZMP)", fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=100)
    plt.close(fig)


# --- the report ---------------------------------------------------------------------------------
LOOPS = (("", "look-ahead loop"), ("_paper", "paper's loop"))
FF_LABEL = {"lqr": "FF LQR", "paper": "FF paper's gains"}   # the run header's ff_stab (sim_biped_run --ff-stab)


def _loop_check(name, h, gait, run, paper: bool, checks: list, ff_stab: str = "paper", fb_K_int: float = 0.0):
    ref = RR.run_loop(h, gait) if paper else RR.run_loop_lookahead(h, gait, ff_stab=ff_stab, fb_K_int=fb_K_int)
    diff = max(float(np.max(np.abs(ref[k] - run[k]))) for k in
               ("a1_x_body", "a1_theta_body", "a2_x_body", "a2_theta_body", "ff_M_mdfd", "fb_M_mdfd", "fb_F_mdfd"))
    what = "paper's loop" if paper else f"look-ahead loop, FF {ff_stab}, FB K_int {fb_K_int:g}"
    checks.append((f"{name}: C {what} (double) = reference, max |diff| of poses and F/M_mdfd", diff, 1e-7))


def _motion_rows(lines, mets, back, which):
    for m in which:
        key, lab = (m, LABEL[m]) if isinstance(m, str) else m
        e, b = mets[key], back[key]
        lines.append(f"| {lab} | {e['rms']:.2f} | {e['peak']:.1f} | {e['exc']:.1f} | {100 * e['frac']:.1f} % | "
                     f"{e['flight_F']:.1f} | {e['flight_M']:.1f} | {b['rms']:.2f}, {b['exc']:.1f}, {b['flight_F']:.1f}, "
                     f"{b['flight_M']:.1f} |")


def mapping_kind(h: dict) -> str:
    """Which constraint 3 made alpha_0 (the gait header's constraint3_* keys; '' if the gait does not say)."""
    if float(h.get("constraint3_approx", 0.0)) == 1.0:
        return "the paper's chain: alpha_0 by (23) + D"
    if float(h.get("constraint3_am", 0.0)) == 1.0:
        return "beyond the paper: alpha_0 by the full model's angular momentum"
    if "constraint3_approx" in h and "constraint3_am" in h:
        return "the paper's mapping: alpha_0 by (23)"
    return ""


def run_order(gait_dir: Path) -> list[str]:
    """The runs, the paper's chain (approximate alpha_0) first, then by name."""
    names = sorted(p.stem for p in gait_dir.glob("*.csv"))
    return sorted(names, key=lambda n: (not mapping_kind(RR.read_gait_header(gait_dir / f"{n}.csv")).startswith("the paper"), n))


def report_run(name: str, gait_dir: Path, runs: Path, out: Path, kms: list[float], lines: list, checks: list):
    h, gait = RR.read_gait(gait_dir / f"{name}.csv")
    hr, run = RR.read_gait(runs / "double" / f"{name}_loop.csv")
    pp = runs / "double" / f"{name}_loop_paper.csv"
    paper = RR.read_gait(pp)[1] if pp.exists() else None
    fp = runs / "double" / f"{name}_loop_ffpaper.csv"
    ffpaper = RR.read_gait(fp) if fp.exists() else None
    ff_stab = str(hr.get("ff_stab", "paper"))
    rb = RR.Robot.from_header(h)
    _loop_check(name, h, gait, run, False, checks, ff_stab, float(hr.get("fb_K_int", 0.0)))
    if ffpaper is not None:
        _loop_check(name, h, gait, ffpaper[1], False, checks, str(ffpaper[0].get("ff_stab", "paper")),
                    float(ffpaper[0].get("fb_K_int", 0.0)))
    if paper is not None:
        _loop_check(name, h, gait, paper, True, checks)
    fl_path = runs / "float" / f"{name}_loop.csv"
    fdiff = None
    if fl_path.exists():
        _, runf = RR.read_gait(fl_path)
        fdiff = (float(np.max(np.abs(runf["a2_x_body"] - run["a2_x_body"]))),
                 float(np.max(np.abs(runf["fb_M_mdfd"] - run["fb_M_mdfd"]))))
    # mapping: constraints 1 and 2 recomputed by the reference's own kinematics
    f0, f1 = RR.feet(gait)
    X, Z, T = RR.links(rb, (gait["a0_x_body"], gait["a0_z_body"], gait["a0_theta_body"]), f0, f1)
    xc, zc = RR.cog(rb, X, Z)
    c12 = max(float(np.max(np.abs(zc - gait["z_cog"]))), float(np.max(np.abs(xc - gait["x_cog"]))))
    checks.append((f"{name}: alpha_0 whole-body CoG = simple model's (constraints 1, 2), max |diff| [m]", c12, 1e-9))
    mets = {m: metrics(h, gait, run, m) for m in MOTIONS + ("p0",)}
    back = {m: metrics(h, gait, run, m, central=False) for m in MOTIONS + ("p0",)}
    if paper is not None:
        for m in ("a1", "a2"):
            mets[f"P{m}"] = metrics(h, gait, paper, m)
            back[f"P{m}"] = metrics(h, gait, paper, m, central=False)
    if ffpaper is not None:
        for m in ("a1", "a2"):
            mets[f"F{m}"] = metrics(h, gait, ffpaper[1], m)
            back[f"F{m}"] = metrics(h, gait, ffpaper[1], m, central=False)
    mg = float(h["m_total"]) * float(h["g"])
    phys = flight_physics(h, gait, run, "a2")
    phys0 = flight_physics(h, gait, run, "a0")
    out.mkdir(parents=True, exist_ok=True)
    pm = {m: mets[f"P{m}"] for m in ("a1", "a2")} if paper is not None else None
    fig12_13(name, h, gait, run, mets, out / f"biped_running_{name}_fig12.png", "M", pm)
    fig12_13(name, h, gait, run, mets, out / f"biped_running_{name}_fig13.png", "F", pm)
    fig14(name, h, gait, run, out / f"biped_running_{name}_fig14.png")
    strip(name, h, gait, run, out / f"biped_running_{name}_strip.png")
    v = float(h["speed"]) * 3.6
    kind = mapping_kind(h)
    order = [mets[m]["rms"] for m in MOTIONS]
    lines += [f"### {v:.0f} km/h ({name}{', ' + kind if kind else ''}): period {h['T_step']:g} s, flight {h['T_flight']:g} s, "
              f"{int(h['steps'])} steps, steady steps 3..{int(h['steps']) - 1}", "",
              f"Gait: step {float(h['speed']) * float(h['T_step']):.3f} m; simple-model constants from the full "
              f"model m_pend = {h['m_pend']:.2f} kg, h = {h['h']:.3f} m, I_wheel = {h['I_wheel']:.3f} kg m^2, "
              f"C_wheel = {h['C_wheel']:.4f} m/rad; mapping: Newton iterations <= "
              f"{int(np.max(gait['newton_iterations']))} (mean {np.mean(gait['newton_iterations']):.2f}), "
              f"residual <= {np.max(gait['newton_residual']):.1e}.", "",
              "Central differences (the reaction at the sample itself, as the gait defines F_z and the ranges); "
              "last column: backward differences (the paper's real-time full model: accelerations of the sample "
              "before, moment arms of this one).", "",
              "| motion | M rms [N m] | M peak [N m] | F excess max [N] | samples outside > 1 % m g | "
              "flight max abs F [N] | flight max abs M [N m] | backward: M rms, F excess, flight F, M |",
              "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    which = ["b0", "p0", "a0", ("a1", f"alpha_1 ({FF_LABEL.get(ff_stab, ff_stab)})"),
             ("a2", f"alpha_2 ({FF_LABEL.get(ff_stab, ff_stab)})")]
    if ffpaper is not None:
        which += [("Fa1", "alpha_1, look-ahead, FF paper's gains"), ("Fa2", "alpha_2, look-ahead, FF paper's gains")]
    if paper is not None:
        which += [("Pa1", "alpha_1, paper's loop"), ("Pa2", "alpha_2, paper's loop")]
    _motion_rows(lines, mets, back, which)
    holds = [order[i] > order[i + 1] for i in range(3)]
    border = [back[m]["rms"] for m in MOTIONS]
    bholds = [border[i] > border[i + 1] for i in range(3)]
    lines += ["", f"Ordering beta_0 > alpha_0 > alpha_1 > alpha_2 (M rms, central): "
              f"{' , '.join(('holds' if ok else 'FAILS') + ' for ' + LABEL[MOTIONS[i]] + ' > ' + LABEL[MOTIONS[i + 1]] for i, ok in enumerate(holds))}"
              f" (backward: {''.join('y' if x else 'n' for x in bholds)}); "
              f"alpha_2 / beta_0 = {100 * order[3] / order[0]:.1f} % (goal < 5 %), alpha_2 / alpha_1 = "
              f"{order[3] / order[2]:.2f}; alpha_2 force excess {mets['a2']['exc']:.1f} N = "
              f"{100 * mets['a2']['exc'] / mg:.1f} % of m g (goal <= 1 %).", "",
              f"Flight (alpha_2): CoG off a parabola with z'' = -g by <= {1000 * phys['res_z']:.2f} mm (height), "
              f"{1000 * phys['res_x']:.2f} mm (horizontal, linear fit); angular momentum about the CoG spreads "
              f"by <= {phys['dL']:.3f} kg m^2/s in a flight (|L| up to {phys['L_scale']:.2f}); alpha_0: "
              f"{1000 * phys0['res_z']:.2f} mm, {1000 * phys0['res_x']:.2f} mm, {phys0['dL']:.3f} kg m^2/s.", ""]
    # ripple and K_M, both loops
    rip = {}
    for suffix, lab in LOOPS:
        base = run if suffix == "" else paper
        if base is None:
            continue
        e0 = mets["a2"] if suffix == "" else mets["Pa2"]
        hb = hr if suffix == "" else RR.read_gait(pp)[0]
        f_r, a_r, hf = ripple(h, e0["M"])
        rip[suffix] = (f_r, a_r)
        km_rows = [("%g" % float(hb.get("K_M_used", h["K_M"])), e0, base)]
        for km in kms:
            p = runs / "double" / f"{name}_loop{suffix}_KM{km:g}.csv"
            if p.exists():
                _, rk = RR.read_gait(p)
                km_rows.append((f"{km:g}", metrics(h, gait, rk, "a2"), rk))
        lines += [f"Ripple of alpha_2's moment, {lab} (K_M = 1/dt): strongest component above 20 Hz at {f_r:.1f} Hz, "
                  f"amplitude {a_r:.2f} N m; all of M above 20 Hz: {hf:.2f} N m rms.", "",
                  "| K_M [1/s] | alpha_2 M rms | ripple (> 20 Hz) rms | strongest (> 20 Hz) | "
                  "low-frequency (< 10 Hz) M_err rms | alpha_2 F excess max |", "| --- | --- | --- | --- | --- | --- |"]
        for km, e, rk in km_rows:
            fk, ak, hf_k = ripple(h, e["M"])
            lines.append(f"| {km} | {e['rms']:.2f} | {hf_k:.2f} | {fk:.0f} Hz, {ak:.2f} N m | "
                         f"{lowpass_rms(h, rk['fb_M_err']):.2f} | {e['exc']:.1f} |")
        lines.append("")
    if fdiff is not None:
        lines += [f"Float build vs double (look-ahead loop): max |diff| alpha_2 x_body {fdiff[0]:.1e} m, "
                  f"FB M_mdfd {fdiff[1]:.2e} N m.", ""]
    res = dict(name=name, kind=kind, v=v, ff_stab=ff_stab, rms=order, brms=border, exc=mets["a2"]["exc"] / mg, bexc=back["a2"]["exc"] / mg,
               flight=(mets["a2"]["flight_F"], mets["a2"]["flight_M"]), ripple=rip.get(""), holds=holds)
    if paper is not None:
        res["paper"] = dict(rms=[mets[m]["rms"] for m in ("a0",)] + [mets["Pa1"]["rms"], mets["Pa2"]["rms"]],
                            exc=mets["Pa2"]["exc"] / mg, flight=(mets["Pa2"]["flight_F"], mets["Pa2"]["flight_M"]),
                            ripple=rip.get("_paper"), brms=[back["Pa1"]["rms"], back["Pa2"]["rms"]],
                            bexc=back["Pa2"]["exc"] / mg)
    if ffpaper is not None:
        res["ffpaper"] = dict(rms=[mets["Fa1"]["rms"], mets["Fa2"]["rms"]], brms=[back["Fa1"]["rms"], back["Fa2"]["rms"]],
                              exc=mets["Fa2"]["exc"] / mg, bexc=back["Fa2"]["exc"] / mg,
                              flight=(mets["Fa2"]["flight_F"], mets["Fa2"]["flight_M"]),
                              ripple=ripple(h, mets["Fa2"]["M"])[:2])
    return res


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m verify.report.biped_running")
    ap.add_argument("--gait", type=Path, default=Path("build/gait"))
    ap.add_argument("--runs", type=Path, default=Path("build/runs"))
    ap.add_argument("--out", type=Path, default=Path("build/report"))
    ap.add_argument("--km", default="")
    args = ap.parse_args(argv)
    kms = [float(v) for v in args.km.split()]
    names = run_order(args.gait)
    lines, checks, summ = [], [], []
    for name in names:
        summ.append(report_run(name, args.gait, args.runs, args.out, kms, lines, checks))
    ok = all(v <= tol for _, v, tol in checks)
    head = ["# BIPED running (Takenaka Sec. 5, Figs. 12-14)", "",
            "Approximate gait from the simple model (derive/biped/gait.py), corrected by the FF and then the FB "
            "stage on the seven-link full model (sim_biped_run); every number below is recomputed from the "
            "motions' poses by the reference full model with central differences (positions and accelerations "
            "of the same sample, the stencil the gait generator defines F_z and the ranges with), and with backward "
            "differences where marked (the paper's real-time full model: the accelerations of the sample before "
            "with the moment arms of this one, lagging by one sample and biased by about m g v dt). Steady steps: "
            "3 to the last but one. Flight: the samples with F_z = 0 (lift-off, flight, touch-down).", "",
            "## Checks", ""]
    head += [f"- {'ok' if v <= tol else 'FAIL'}: {what}: {v:.2e} (tolerance {tol:.0e})" for what, v, tol in checks]
    head += ["", "## Summary", "",
             "Central differences (backward in brackets). Look-ahead loop: the FF stage on alpha_0's reaction at the "
             "sample (its next pose is known), the FB stage with its internal model (docs/biped_running.md); "
             "FF LQR: the FF stage's stabilization moments from the LQR of params/biped.toml [lqr] (the flywheel's "
             "angular momentum returned in stance through the pendulum, no moment about the target ZMP) and the FB "
             "stage's pendulum stabilization a PI on its offset from the target (control.fb_K_int; make's "
             "result), FF paper's gains: (43)-(44) and the flywheel PD in both stages of the same loop (no PI, "
             "the last session's loop); "
             "paper's loop: Sec. 4.5 as printed (backward differences, integral of M_err).", "",
             "| speed, loop | M rms beta_0 / alpha_0 / alpha_1 / alpha_2 [N m] | ordering | "
             "alpha_2/beta_0 | alpha_2 F excess / m g | alpha_2 flight max abs F, M | ripple |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    def order_text(r4, holds):
        if r4[1] < 0.05 and r4[2] < 0.05 and r4[3] < 0.05:
            return "alpha_0 exact, kept"
        return "holds" if all(holds) else "partly: " + "".join("y" if x else "n" for x in holds)

    for s in summ:
        rp = s["ripple"] or (0.0, 0.0)
        head.append(f"| {s['v']:.0f} km/h {s['name']}, look-ahead, {FF_LABEL.get(s['ff_stab'], s['ff_stab'])} | "
                    f"{' / '.join(f'{r:.2f}' for r in s['rms'])} "
                    f"({' / '.join(f'{r:.2f}' for r in s['brms'])}) | "
                    f"{order_text(s['rms'], s['holds'])} | "
                    f"{100 * s['rms'][3] / s['rms'][0]:.1f} % | {100 * s['exc']:.2f} % ({100 * s['bexc']:.1f} %) | "
                    f"{s['flight'][0]:.1f} N, {s['flight'][1]:.1f} N m | {rp[0]:.0f} Hz, {rp[1]:.2f} N m |")
        if "ffpaper" in s:
            q = s["ffpaper"]
            r4 = [s["rms"][0], s["rms"][1], q["rms"][0], q["rms"][1]]
            hq = [r4[i] > r4[i + 1] for i in range(3)]
            rq = q["ripple"] or (0.0, 0.0)
            head.append(f"| {s['v']:.0f} km/h {s['name']}, look-ahead, FF paper's gains | "
                        f"{' / '.join(f'{r:.2f}' for r in r4)} "
                        f"({s['brms'][0]:.2f} / {s['brms'][1]:.2f} / {q['brms'][0]:.2f} / {q['brms'][1]:.2f}) | "
                        f"{order_text(r4, hq)} | "
                        f"{100 * r4[3] / r4[0]:.1f} % | {100 * q['exc']:.2f} % ({100 * q['bexc']:.1f} %) | "
                        f"{q['flight'][0]:.1f} N, {q['flight'][1]:.1f} N m | {rq[0]:.0f} Hz, {rq[1]:.2f} N m |")
        if "paper" in s:
            q = s["paper"]
            r4 = [s["rms"][0], s["rms"][1], q["rms"][1], q["rms"][2]]
            hq = [r4[i] > r4[i + 1] for i in range(3)]
            rq = q["ripple"] or (0.0, 0.0)
            head.append(f"| {s['v']:.0f} km/h {s['name']}, paper's | {' / '.join(f'{r:.2f}' for r in r4)} "
                        f"({s['brms'][0]:.2f} / {s['brms'][1]:.2f} / {q['brms'][0]:.2f} / {q['brms'][1]:.2f}) | "
                        f"{order_text(r4, hq)} | "
                        f"{100 * r4[3] / r4[0]:.1f} % | {100 * q['exc']:.2f} % ({100 * q['bexc']:.1f} %) | "
                        f"{q['flight'][0]:.1f} N, {q['flight'][1]:.1f} N m | {rq[0]:.0f} Hz, {rq[1]:.2f} N m |")
    head += ["", "ordering: y/n for beta_0 > alpha_0, alpha_0 > alpha_1, alpha_1 > alpha_2."]
    kinds = [f"{s['name']}: {s['kind']}" for s in summ if s["kind"]]
    if kinds:
        head += ["", "Runs: " + "; ".join(kinds) + "."]
    head += ["", "## Per run", ""]
    args.out.mkdir(parents=True, exist_ok=True)
    tmp = args.out / ".biped_running_summary.md.tmp"
    tmp.write_text("\n".join(head + lines) + "\n")
    tmp.replace(args.out / "biped_running_summary.md")
    if not ok:
        print("biped_running: a check failed (see biped_running_summary.md)", file=sys.stderr)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
