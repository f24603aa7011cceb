/*
 * WIP simulation side (session 9): the plant (wip_plant.h: RK4, sensor model),
 * the mismatched plant model (wip_plant_model.h: init, setters, ops) and the
 * closed-loop stand-up (wip_standup.h: run, run_with, run_config, the nominal
 * plant's ops).  Host and emulated-MCU simulations and other simulators call
 * them, so every input is hostile: no trap, no undefined behaviour (the
 * sanitizers, -fsanitize=float-cast-overflow included), the documented
 * results: saturated / wrapped sensor readings, WIP_ERR_ARGUMENT with the sink
 * never called for a bad run request, one sample per control instant
 * otherwise, finite states for moderate finite inputs.
 */
#include <math.h>
#include <string.h>

#include "fuzz.h"
#include "wip_plant.h"
#include "wip_plant_model.h"
#include "wip_standup.h"

typedef struct {
    uint64_t n;          /* samples seen */
    int finite;          /* every sample's plant state and torque finite */
} fz_sink_t;

static void sink(void *user, const wip_standup_sample_t *s)
{
    fz_sink_t *k = (fz_sink_t *)user;
    k->n++;
    k->finite = k->finite && isfinite(s->x.q[0]) && isfinite(s->x.q[1]) && isfinite(s->x.dq[0])
                && isfinite(s->x.dq[1]) && isfinite(s->tau_act) && isfinite(s->out.tau_w);
}

static int bounded(ipc_real_t x, ipc_real_t b)
{
    return isfinite(x) && IPC_FABS(x) <= b;
}

static void fuzz_plant(fz_t *f)
{
    const ipc_real_t psi_edges[] = {WIP_PSI_DOMAIN, -WIP_PSI_DOMAIN, IPC_REAL(0.0)};
    /* the encoder wraps at |count| = 2^31: theta_w = 2^31 2 pi / (gamma COUNTS) */
    const ipc_real_t wrap = IPC_REAL(2147483648.0) * IPC_REAL(6.283185307179586)
                            / (WIP_GAMMA * (ipc_real_t)WIP_ENCODER_COUNTS);
    const ipc_real_t th_edges[] = {wrap, -wrap, IPC_REAL(2.0) * wrap, IPC_REAL(1e6)};
    const ipc_real_t rate_edges[] = {IPC_REAL(32767.5) * WIP_GYRO_LSB, IPC_REAL(-32768.5) * WIP_GYRO_LSB};
    const ipc_real_t dt_edges[] = {IPC_REAL(0.0), WIP_DT_PLANT};
    wip_plant_state_t x;
    wip_sensors_t s;
    ipc_real_t tau, dt;
    x.q[0] = fz_real(f, IPC_REAL(-3.2), IPC_REAL(3.2), psi_edges, 3);
    x.q[1] = fz_int(f, 0, 1) ? fz_real(f, IPC_REAL(-100.0), IPC_REAL(100.0), th_edges, 4)
                             : fz_real(f, IPC_REAL(-3.0) * wrap, IPC_REAL(3.0) * wrap, th_edges, 4);
    x.dq[0] = fz_real(f, IPC_REAL(-40.0), IPC_REAL(40.0), rate_edges, 2);
    x.dq[1] = fz_real(f, IPC_REAL(-500.0), IPC_REAL(500.0), NULL, 0);
    tau = fz_real(f, IPC_REAL(-2.0) * WIP_TAU_MAX, IPC_REAL(2.0) * WIP_TAU_MAX, NULL, 0);
    dt = fz_real(f, IPC_REAL(0.0), WIP_DT_PLANT, dt_edges, 2);

    memset(&s, 0xA5, sizeof s);
    FZ_CALL(f, wip_plant_sense);
    wip_plant_sense(&x, &s);
    {
        /* the documented reading, computed here from the definition */
        const ipc_real_t raw = IPC_FLOOR(x.dq[0] / WIP_GYRO_LSB + IPC_REAL(0.5));
        const int16_t gyro = isnan(raw) ? 0 : raw >= IPC_REAL(32767.0) ? 32767 : raw <= IPC_REAL(-32768.0) ? -32768
                                                                                         : (int16_t)raw;
        const ipc_real_t c = IPC_FLOOR(WIP_GAMMA * (x.q[1] - x.q[0])
                                       * ((ipc_real_t)WIP_ENCODER_COUNTS / IPC_REAL(6.283185307179586)));
        FZ_CHECK(f, s.gyro == gyro, "wip_plant_sense: gyro = round(psi' / LSB) saturated to int16, NaN reads 0");
        FZ_CHECK(f, s.encoder[0] == s.encoder[1], "wip_plant_sense: both encoders read the same");
        if (!isfinite(c)) {
            FZ_CHECK(f, s.encoder[0] == 0, "wip_plant_sense: a non-finite angle reads 0");
        } else if (IPC_FABS(c) < IPC_REAL(2147483648.0)) {
            FZ_CHECK(f, s.encoder[0] == (int32_t)c, "wip_plant_sense: in range, the count itself");
        } else {
            /* wrapped modulo 2^32: the difference is a whole number of 2^32 (exact in double for |c| < 2^53) */
            const double d = (double)c - (double)s.encoder[0];
            FZ_CHECK(f, !(IPC_FABS(c) < IPC_REAL(9.0e15)) || fmod(d, 4294967296.0) == 0.0,
                     "wip_plant_sense: beyond int32 the count wraps modulo 2^32");
        }
    }
    {
        const int mod = bounded(x.q[0], IPC_REAL(1e4)) && bounded(x.q[1], IPC_REAL(1e6)) && bounded(x.dq[0], IPC_REAL(1e3))
                        && bounded(x.dq[1], IPC_REAL(1e3)) && bounded(tau, IPC_REAL(1e3)) && dt > IPC_REAL(0.0)
                        && dt <= WIP_DT_PLANT;
        FZ_CALL(f, wip_plant_rk4);
        wip_plant_rk4(&x, tau, dt);
        if (mod) {
            FZ_CHECK(f, isfinite(x.q[0]) && isfinite(x.q[1]) && isfinite(x.dq[0]) && isfinite(x.dq[1]),
                     "wip_plant_rk4: finite for a moderate finite state, torque and 0 < dt <= WIP_DT_PLANT");
        }
    }
}

/* A parameter set: the defaults, each field scaled by [0.5, 2] (moderate), or hostile per field. */
static int plant_params(fz_t *f, wip_model_params_t *mp)
{
    const wip_model_params_t def = WIP_MODEL_PARAMS_DEFAULT;
    const int64_t kind = fz_int(f, 0, 3);
    ipc_real_t *p = &mp->M_g;
    *mp = def;
    for (int i = 0; i < 10 && kind > 0; ++i) {
        const ipc_real_t d = (&def.M_g)[i];
        if (kind == 1) {
            p[i] = d * (ipc_real_t)(0.5 + 1.5 * fz_unit(f));
        } else {
            const ipc_real_t edges[] = {IPC_REAL(0.0), -d, d};
            p[i] = fz_int(f, 0, 2) == 0 ? d : fz_real(f, IPC_REAL(-2.0) * d, IPC_REAL(2.0) * d, edges, 3);
        }
    }
    return kind <= 1;   /* moderate */
}

static int status_known(int st)
{
    return st == WIP_OK || st == WIP_ERR_ARGUMENT || st == WIP_ERR_LIMIT || st == WIP_ERR_NUMERIC
           || st == WIP_ERR_DOMAIN || st == WIP_ERR_FAULT;
}

/* One run request: t_end moderate (a few dozen control instants) or hostile. */
static ipc_real_t run_t_end(fz_t *f)
{
    const ipc_real_t edges[] = {IPC_REAL(0.0), WIP_STANDUP_T_END_MAX, IPC_REAL(-0.0), IPC_REAL(4.3e6)};
    if (fz_int(f, 0, 3) == 0) {
        ipc_real_t t = fz_real(f, IPC_REAL(-1.0), IPC_REAL(0.03), edges, 4);
        /* a request in range but long: not run here (cost); the edges beyond the range are */
        return (t >= IPC_REAL(0.0) && t <= WIP_STANDUP_T_END_MAX && t > IPC_REAL(0.05)) ? IPC_REAL(0.02) : t;
    }
    return (ipc_real_t)(0.03 * fz_unit(f));
}

static void check_run(fz_t *f, int st, const fz_sink_t *k, ipc_real_t t_end, int init_ok, const char *name)
{
    const int t_ok = t_end >= IPC_REAL(0.0) && t_end <= WIP_STANDUP_T_END_MAX;
    (void)name;
    FZ_CHECK(f, status_known(st), "wip_standup_run*: a documented status");
    if (!t_ok || !init_ok) {
        FZ_CHECK(f, st == WIP_ERR_ARGUMENT && k->n == 0u,
                 "wip_standup_run*: WIP_ERR_ARGUMENT, sink never called, for t_end outside [0, T_END_MAX] or a bad init");
    } else {
        const uint64_t want = (uint64_t)(uint32_t)(t_end / WIP_PERIOD + IPC_REAL(0.5)) + 1u;
        FZ_CHECK(f, st != WIP_ERR_ARGUMENT && k->n == want,
                 "wip_standup_run*: one sample per control instant of [0, t_end]");
    }
}

static void fuzz_standup(fz_t *f)
{
    const ipc_real_t seat_edges[] = {-WIP_PSI_DOMAIN, WIP_PSI_DOMAIN, IPC_REAL(0.0)};
    const ipc_real_t tf_edges[] = {WIP_PERIOD, IPC_REAL(0.0), WIP_T_F_MAX};
    const ipc_real_t psi_0 = fz_real(f, IPC_REAL(-0.3), IPC_REAL(0.0), seat_edges, 3);
    const ipc_real_t t_f = fz_real(f, IPC_REAL(0.5), IPC_REAL(2.0), tf_edges, 3);
    const int order = fz_int(f, 0, 7) == 0 ? (int)fz_int(f, -1, 8) : (int)fz_int(f, 5, 6);
    const int init_ok = isfinite(psi_0) && IPC_FABS(psi_0) <= WIP_PSI_DOMAIN && t_f >= WIP_PERIOD && t_f <= WIP_T_F_MAX
                        && (order == 5 || order == 6);
    const int moderate_run = IPC_FABS(psi_0) <= IPC_REAL(0.3);
    ipc_real_t t_end = run_t_end(f);
    fz_sink_t k = {0u, 1};
    int st;

    /* the nominal plant */
    FZ_CALL(f, wip_standup_run);
    st = wip_standup_run(psi_0, t_f, order, t_end, sink, &k);
    check_run(f, st, &k, t_end, init_ok, "wip_standup_run");
    if (init_ok && moderate_run) {
        FZ_CHECK(f, k.finite, "wip_standup_run: finite states on the nominal plant for a valid request");
    }
    FZ_CHECK(f, wip_standup_run(psi_0, t_f, order, IPC_REAL(0.01), NULL, &k) == WIP_ERR_ARGUMENT,
             "wip_standup_run: sink NULL is WIP_ERR_ARGUMENT");

    /* the mismatched plant model, every setter with hostile values */
    {
        wip_plant_model_t m;
        wip_model_params_t mp;
        wip_model_t check;
        const ipc_real_t lag_edges[] = {IPC_REAL(0.0), WIP_DT_PLANT, IPC_REAL(1e-30), IPC_REAL(0.00125)};
        const int params_moderate = plant_params(f, &mp);
        const ipc_real_t lag = fz_real(f, IPC_REAL(-0.01), IPC_REAL(0.01), lag_edges, 4);
        const ipc_real_t bias = fz_real(f, IPC_REAL(-0.05), IPC_REAL(0.05), NULL, 0);
        const ipc_real_t noise = fz_real(f, IPC_REAL(-0.01), IPC_REAL(0.05), NULL, 0);
        const ipc_real_t push_t = fz_real(f, IPC_REAL(-1.0), IPC_REAL(0.03), NULL, 0);
        const ipc_real_t push_dpsi = fz_real(f, IPC_REAL(-2.0), IPC_REAL(2.0), NULL, 0);
        const ipc_real_t mu = fz_real(f, IPC_REAL(-0.5), IPC_REAL(1.5), NULL, 0);
        const int prepared = wip_model_prepare(&mp, &check) == WIP_OK;
        wip_plant_ops_t ops;
        fz_garbage(f, &m, sizeof m);
        FZ_CALL(f, wip_plant_model_init);
        wip_plant_model_init(&m, &mp, lag);
        FZ_CHECK(f, m.motor_lag == IPC_REAL(0.0) || m.motor_lag >= WIP_DT_PLANT,
                 "wip_plant_model_init: a lag below WIP_DT_PLANT, negative or NaN is none");
        FZ_CHECK(f, !(lag >= WIP_DT_PLANT) || m.motor_lag == lag, "wip_plant_model_init: a lag >= WIP_DT_PLANT kept");
        if (!prepared) {
            int all_nan = 1;
            for (int i = 0; i < (int)(sizeof m.model / sizeof m.model.c0); ++i) {
                all_nan = all_nan && isnan((&m.model.c0)[i]);
            }
            FZ_CHECK(f, all_nan, "wip_plant_model_init: invalid parameters give an all-NaN model");
        }
        FZ_CALL(f, wip_plant_model_set_seat);
        wip_plant_model_set_seat(&m, (int)fz_int(f, -2, 2));
        FZ_CHECK(f, m.seat == 0 || m.seat == 1, "wip_plant_model_set_seat: 0 or 1");
        FZ_CALL(f, wip_plant_model_set_gyro);
        wip_plant_model_set_gyro(&m, bias, noise, (uint32_t)fz_u64(f));
        FZ_CHECK(f, m.gyro_noise >= IPC_REAL(0.0) && m.rng != 0u, "wip_plant_model_set_gyro: noise >= 0 (NaN: none), a seed");
        FZ_CALL(f, wip_plant_model_set_push);
        wip_plant_model_set_push(&m, push_t, push_dpsi);
        FZ_CALL(f, wip_plant_model_set_floor);
        wip_plant_model_set_floor(&m, mu, (int)fz_int(f, -1, 2));
        FZ_CHECK(f, m.mu >= IPC_REAL(0.0) && (m.voltage_limit == 0 || m.voltage_limit == 1),
                 "wip_plant_model_set_floor: mu >= 0 (NaN, negative: off), voltage limit 0 or 1");
        FZ_CALL(f, wip_plant_model_ops);
        ops = wip_plant_model_ops(&m);
        FZ_CHECK(f, ops.plant == &m && ops.reset && ops.advance && ops.observe && ops.sense,
                 "wip_plant_model_ops: the model's four operations");
        t_end = run_t_end(f);
        k.n = 0u;
        k.finite = 1;
        FZ_CALL(f, wip_standup_run_with);
        st = wip_standup_run_with(&ops, psi_0, t_f, order, t_end, sink, &k);
        check_run(f, st, &k, t_end, init_ok, "wip_standup_run_with");
        if (init_ok && moderate_run && params_moderate && bounded(bias, IPC_REAL(0.1)) && bounded(push_dpsi, IPC_REAL(2.0))
            && (isnan(noise) || noise <= IPC_REAL(0.05)) && (isnan(mu) || mu <= IPC_REAL(2.0))) {
            FZ_CHECK(f, k.finite, "wip_standup_run_with: finite states on a moderate plant model");
        }
        FZ_CHECK(f, wip_standup_run_with(NULL, psi_0, t_f, order, IPC_REAL(0.01), sink, &k) == WIP_ERR_ARGUMENT,
                 "wip_standup_run_with: plant NULL is WIP_ERR_ARGUMENT");
        {
            wip_plant_ops_t broken = ops;
            const int64_t which = fz_int(f, 0, 2);
            if (which == 0) {
                broken.reset = NULL;
            } else if (which == 1) {
                broken.advance = NULL;
            } else {
                broken.observe = NULL;
            }
            k.n = 0u;
            FZ_CHECK(f, wip_standup_run_with(&broken, psi_0, t_f, order, IPC_REAL(0.01), sink, &k) == WIP_ERR_ARGUMENT
                            && k.n == 0u,
                     "wip_standup_run_with: a NULL reset, advance or observe is WIP_ERR_ARGUMENT");
        }
    }

    /* a configuration on the nominal plant's ops */
    {
        wip_nominal_plant_t storage;
        wip_plant_ops_t ops;
        wip_controller_config_t cfg;
        int st_init;
        wip_controller_t probe;
        fz_garbage(f, &storage, sizeof storage);
        FZ_CALL(f, wip_nominal_plant_ops);
        ops = wip_nominal_plant_ops(&storage);
        FZ_CHECK(f, ops.plant == &storage && ops.reset && ops.advance && ops.observe && ops.sense == NULL,
                 "wip_nominal_plant_ops: the storage, three operations, the ideal sensor");
        cfg.psi_seat = psi_0;
        cfg.t_f = t_f;
        cfg.trajectory = fz_int(f, 0, 3) == 0 ? WIP_TRAJECTORY_EXACT : order;
        cfg.machine = (int)fz_int(f, 0, 1);
        cfg.seat_time = fz_real(f, WIP_PERIOD, IPC_REAL(0.02), NULL, 0);
        cfg.check_limits = (int)fz_int(f, 0, 1);
        cfg.tvlqr = (int)fz_int(f, 0, 1);
        st_init = wip_controller_init_config(&probe, &cfg);
        t_end = run_t_end(f);
        k.n = 0u;
        k.finite = 1;
        FZ_CALL(f, wip_standup_run_config);
        st = wip_standup_run_config(&ops, &cfg, t_end, sink, &k);
        if (st_init != WIP_OK) {
            FZ_CHECK(f, st == st_init && k.n == 0u, "wip_standup_run_config: the init's status, sink never called");
        } else {
            check_run(f, st, &k, t_end, 1, "wip_standup_run_config");
            if (moderate_run) {
                FZ_CHECK(f, k.finite, "wip_standup_run_config: finite states on the nominal plant");
            }
        }
        FZ_CHECK(f, wip_standup_run_config(&ops, NULL, IPC_REAL(0.01), sink, &k) == WIP_ERR_ARGUMENT,
                 "wip_standup_run_config: cfg NULL is WIP_ERR_ARGUMENT");
    }
}

void fz_wip_sim(fz_t *f, int runs)
{
    fuzz_plant(f);
    if (runs) {
        fuzz_standup(f);
    }
}
