/*
 * Contracts of the robots of the generic planar multibody path (derive/mechanics/, templates/mechanics/):
 * every robot it emits has the same functions (<name>_frames ... <name>_linearize, and
 * <name>_ground_reaction for a floating base), so one table-driven body checks them all, one row per robot
 * (FZ_PLANAR_ROBOTS below; a third robot is one row there and its name in mk/fuzz.mk FUZZ_PLANAR_ROBOTS).
 *
 * The contracts: the kinematic and dynamic kernels give finite results for moderate finite inputs and
 * never trap for any input (the sanitizers abort on a trap, an overflow or an out-of-bounds write); the
 * mass matrix has a positive diagonal and is symmetric, the kinetic energy is >= 0; the status functions
 * follow their header (forward dynamics / linearization: <NAME>_ERR_SINGULAR with all-NaN outputs,
 * <NAME>_ERR_NUMERIC with the outputs unwritten, OK only with finite outputs, OK for moderate inputs).
 * A row may add robot-specific contracts (biped_full: its BIPED-loop functions, fuzz_biped_full_model.c).
 *
 * Every buffer is allocated with exactly the size the header declares (from the row's n_bodies and
 * n_points), so a row that undercounts is a heap-buffer-overflow under ASan and one that overcounts leaves
 * entries unwritten that valgrind (test_fuzz memcheck) reports as uninitialized reads.
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "biped_full.h"
#include "dpcart.h"
#include "fuzz.h"

#define FZ_UNWRITTEN IPC_REAL(777.0)   /* sentinel: an output left unwritten keeps it */

#if IPC_REAL_IS_FLOAT
#define FZ_PLANAR_TOL IPC_REAL(1e-3)
#else
#define FZ_PLANAR_TOL IPC_REAL(1e-9)
#endif

typedef void (*fz_q_fn)(const ipc_real_t *q, ipc_real_t *out);
typedef void (*fz_qdq_fn)(const ipc_real_t *q, const ipc_real_t *dq, ipc_real_t *out);
typedef void (*fz_qdqddq_fn)(const ipc_real_t *q, const ipc_real_t *dq, const ipc_real_t *ddq, ipc_real_t *out);
typedef void (*fz_point_fn)(const ipc_real_t *q, const ipc_real_t *dq, ipc_real_t x_P, ipc_real_t z_P, ipc_real_t *out);
typedef void (*fz_gr_fn)(const ipc_real_t *q, const ipc_real_t *dq, const ipc_real_t *ddq, ipc_real_t x_P,
                         ipc_real_t z_P, ipc_real_t *out);
typedef void (*fz_u_fn)(const ipc_real_t *u, ipc_real_t *Q);
typedef void (*fz_jac_fn)(const ipc_real_t *q, const ipc_real_t *dq, const ipc_real_t *ddq, ipc_real_t *Dq,
                          ipc_real_t *Ddq);
typedef int32_t (*fz_fd_fn)(const ipc_real_t *q, const ipc_real_t *dq, const ipc_real_t *u, ipc_real_t *ddq);
typedef int32_t (*fz_lin_fn)(const ipc_real_t *q, const ipc_real_t *dq, const ipc_real_t *u, ipc_real_t *A,
                             ipc_real_t *B);
typedef void (*fz_extra_fn)(fz_t *f, const ipc_real_t *q, const ipc_real_t *dq, int mod);

/* One robot of the generic path: its sizes, how it is sampled, its status codes and its functions. */
typedef struct {
    const char *name;
    int n, nu;                 /* <NAME>_N generalized coordinates, <NAME>_NU inputs */
    int n_bodies, n_points;    /* frames[3 n_bodies], coms[2 n_bodies], points[2 n_points] (the header's sizes) */
    ipc_real_t q_scale;        /* |q| of the usual range: uniform in [-q_scale, q_scale] */
    int linearize_one_in;      /* linearize on one call in this many (1: every call; it costs ~2 n forward dynamics) */
    int32_t ok, err_singular, err_numeric;
    struct {
        const char *frames, *coms, *cog, *points, *mass_matrix, *bias, *inverse_dynamics, *energy, *momentum,
            *ground_reaction, *actuation, *id_jacobians, *forward_dynamics, *linearize;
    } names;
    fz_q_fn frames, coms, cog, points, mass_matrix;
    fz_qdq_fn bias, energy;
    fz_qdqddq_fn inverse_dynamics;
    fz_point_fn momentum;
    fz_gr_fn ground_reaction;  /* floating base only, else NULL */
    fz_u_fn actuation;
    fz_jac_fn id_jacobians;
    fz_fd_fn forward_dynamics;
    fz_lin_fn linearize;
    fz_extra_fn extra;         /* robot-specific contracts on the same q, dq (NULL: none) */
} fz_planar_robot_t;

/* A row: p the C prefix, P the macro prefix; GR is FZ_PLANAR_GR(p) (floating base) or FZ_PLANAR_NO_GR. */
#define FZ_PLANAR_GR(p) #p "_ground_reaction", p##_ground_reaction
#define FZ_PLANAR_NO_GR NULL, NULL
#define FZ_PLANAR_ROW(p, P, n_bodies, n_points, q_scale, linearize_one_in, extra, GR)                                 \
    { #p, P##_N, P##_NU, n_bodies, n_points, q_scale, linearize_one_in, P##_OK, P##_ERR_SINGULAR, P##_ERR_NUMERIC,   \
      FZ_PLANAR_NAMES(p, GR), p##_frames, p##_coms, p##_cog, p##_points, p##_mass_matrix, p##_bias, p##_energy,     \
      p##_inverse_dynamics, p##_momentum, FZ_PLANAR_FN2(GR), p##_actuation, p##_id_jacobians, p##_forward_dynamics, \
      p##_linearize, extra }
/* GR expands to two arguments before these are rescanned: name and function of the ground reaction */
#define FZ_PLANAR_NAMES(p, gr_name, gr_fn)                                                                   \
    { #p "_frames", #p "_coms", #p "_cog", #p "_points", #p "_mass_matrix", #p "_bias", #p "_inverse_dynamics", \
      #p "_energy", #p "_momentum", gr_name, #p "_actuation", #p "_id_jacobians", #p "_forward_dynamics",      \
      #p "_linearize" }
#define FZ_PLANAR_FN2(gr_name, gr_fn) gr_fn

/* The order of the rows is the order of the seeded driver's calls (fuzz_main.c): keep it. */
static const fz_planar_robot_t FZ_PLANAR_ROBOTS[] = {
    /* seven-link biped (params/biped_full.toml): floating base, 7 bodies, 10 named points */
    FZ_PLANAR_ROW(biped_full, BIPED_FULL, 7, 10, IPC_REAL(1.5), 8, fz_biped_full_model, FZ_PLANAR_GR(biped_full)),
    /* double pendulum on a cart (params/dpcart.toml): cart, link_1, link_2; the two tips */
    FZ_PLANAR_ROW(dpcart, DPCART, 3, 2, IPC_REAL(3.2), 1, NULL, FZ_PLANAR_NO_GR),
};

int fz_planar_count(void)
{
    return (int)(sizeof FZ_PLANAR_ROBOTS / sizeof FZ_PLANAR_ROBOTS[0]);
}

/* A contract of robot r: "<name><what>" on failure (built only then). */
#define FZ_RCHECK(f, r, cond, what)                                                                   \
    do {                                                                                              \
        (f)->checks++;                                                                                \
        if (!(cond)) {                                                                                \
            planar_fail((f), (r), __LINE__, (what), #cond);                                           \
        }                                                                                             \
    } while (0)

static void planar_fail(fz_t *f, const fz_planar_robot_t *r, int line, const char *what, const char *cond)
{
    char contract[256];
    snprintf(contract, sizeof contract, "%s%s", r->name, what);
    fz_fail(f, __FILE__, line, contract, cond);
}

static ipc_real_t *alloc(int n)
{
    ipc_real_t *p = (ipc_real_t *)malloc((size_t)n * sizeof *p);
    if (p == NULL) {
        fprintf(stderr, "fuzz: out of memory\n");
        abort();
    }
    return p;
}

static void vec(fz_t *f, ipc_real_t *v, int n, ipc_real_t scale, int hostile)
{
    for (int i = 0; i < n; ++i) {
        v[i] = hostile ? fz_real(f, -scale, scale, NULL, 0)
                       : (ipc_real_t)((double)scale * (2.0 * fz_unit(f) - 1.0));
    }
}

static int finite_bounded(const ipc_real_t *v, int n, ipc_real_t bound)
{
    for (int i = 0; i < n; ++i) {
        if (!isfinite(v[i]) || IPC_FABS(v[i]) > bound) {
            return 0;
        }
    }
    return 1;
}

static int all_equal(const ipc_real_t *v, int n, ipc_real_t value)
{
    for (int i = 0; i < n; ++i) {
        if (!(v[i] == value)) {
            return 0;
        }
    }
    return 1;
}

static int all_nan(const ipc_real_t *v, int n)
{
    for (int i = 0; i < n; ++i) {
        if (!isnan(v[i])) {
            return 0;
        }
    }
    return 1;
}

static void fill(ipc_real_t *v, int n, ipc_real_t value)
{
    for (int i = 0; i < n; ++i) {
        v[i] = value;
    }
}

/* The forward dynamics' and the linearization's status contracts. */
static void check_forward_dynamics(fz_t *f, const fz_planar_robot_t *r, const ipc_real_t *q, const ipc_real_t *dq,
                                   const ipc_real_t *u, int mod)
{
    const int n = r->n;
    ipc_real_t *ddq = alloc(n);
    int32_t rc;
    fz_count_call(f, r->names.forward_dynamics);
    fill(ddq, n, FZ_UNWRITTEN);
    rc = r->forward_dynamics(q, dq, u, ddq);
    FZ_RCHECK(f, r, rc == r->ok || rc == r->err_singular || rc == r->err_numeric, "_forward_dynamics: status");
    if (rc == r->err_singular) {
        FZ_RCHECK(f, r, all_nan(ddq, n), "_forward_dynamics: ddq all NaN on ERR_SINGULAR");
    } else if (rc == r->err_numeric) {
        FZ_RCHECK(f, r, all_equal(ddq, n, FZ_UNWRITTEN), "_forward_dynamics: ddq unwritten on ERR_NUMERIC");
    } else {
        FZ_RCHECK(f, r, fz_all_finite(ddq, n), "_forward_dynamics: OK only with a finite ddq");
    }
    if (mod) {
        FZ_RCHECK(f, r, rc == r->ok, "_forward_dynamics: M positive definite for moderate q");
    }
    free(ddq);
}

static void check_linearize(fz_t *f, const fz_planar_robot_t *r, const ipc_real_t *q, const ipc_real_t *dq,
                            const ipc_real_t *u, int mod)
{
    const int nA = 4 * r->n * r->n, nB = 2 * r->n * r->nu;
    ipc_real_t *A = alloc(nA), *B = alloc(nB);
    int32_t rc;
    fz_count_call(f, r->names.linearize);
    fill(A, nA, FZ_UNWRITTEN);
    fill(B, nB, FZ_UNWRITTEN);
    rc = r->linearize(q, dq, u, A, B);
    FZ_RCHECK(f, r, rc == r->ok || rc == r->err_singular || rc == r->err_numeric, "_linearize: status");
    if (rc == r->err_numeric) {
        FZ_RCHECK(f, r, all_equal(A, nA, FZ_UNWRITTEN) && all_equal(B, nB, FZ_UNWRITTEN),
                  "_linearize: A, B unwritten on ERR_NUMERIC");
    } else if (rc != r->ok) {
        FZ_RCHECK(f, r, all_nan(A, nA) && all_nan(B, nB), "_linearize: A, B all NaN on ERR_SINGULAR");
    } else {
        FZ_RCHECK(f, r, fz_all_finite(A, nA) && fz_all_finite(B, nB), "_linearize: OK only with finite A, B");
    }
    if (mod) {
        FZ_RCHECK(f, r, rc == r->ok, "_linearize: OK for moderate inputs");
    }
    free(A);
    free(B);
}

void fz_planar(fz_t *f, int robot)
{
    const fz_planar_robot_t *r = &FZ_PLANAR_ROBOTS[robot];
    const int n = r->n, nu = r->nu, nf = 3 * r->n_bodies, nc = 2 * r->n_bodies, np = 2 * r->n_points;
    ipc_real_t *q = alloc(n), *dq = alloc(n), *ddq = alloc(n), *u = alloc(nu);
    ipc_real_t *frames = alloc(nf), *coms = alloc(nc), *cog = alloc(2), *points = alloc(np), *M = alloc(n * n);
    ipc_real_t *h = alloc(n), *Q = alloc(n), *TU = alloc(2), *mom = alloc(3), *gr = alloc(3), *Qa = alloc(n);
    ipc_real_t *Dq = alloc(n * n), *Ddq = alloc(n * n);
    const int hostile = fz_int(f, 0, 3) == 0;
    int mod;
    vec(f, q, n, r->q_scale, hostile);
    vec(f, dq, n, IPC_REAL(10.0), hostile);
    vec(f, ddq, n, IPC_REAL(50.0), hostile);
    vec(f, u, nu, IPC_REAL(200.0), hostile);
    mod = finite_bounded(q, n, IPC_REAL(10.0)) && finite_bounded(dq, n, IPC_REAL(1e3))
          && finite_bounded(ddq, n, IPC_REAL(1e4)) && finite_bounded(u, nu, IPC_REAL(1e4));

    fz_count_call(f, r->names.frames);
    r->frames(q, frames);
    fz_count_call(f, r->names.coms);
    r->coms(q, coms);
    fz_count_call(f, r->names.cog);
    r->cog(q, cog);
    fz_count_call(f, r->names.points);
    r->points(q, points);
    fz_count_call(f, r->names.mass_matrix);
    r->mass_matrix(q, M);
    fz_count_call(f, r->names.bias);
    r->bias(q, dq, h);
    fz_count_call(f, r->names.inverse_dynamics);
    r->inverse_dynamics(q, dq, ddq, Q);
    fz_count_call(f, r->names.energy);
    r->energy(q, dq, TU);
    fz_count_call(f, r->names.momentum);
    r->momentum(q, dq, q[0], IPC_REAL(0.0), mom);
    if (r->ground_reaction != NULL) {
        fz_count_call(f, r->names.ground_reaction);
        r->ground_reaction(q, dq, ddq, q[0], IPC_REAL(0.0), gr);
    } else {
        fill(gr, 3, IPC_REAL(0.0));
    }
    fz_count_call(f, r->names.actuation);
    r->actuation(u, Qa);
    fz_count_call(f, r->names.id_jacobians);
    r->id_jacobians(q, dq, ddq, Dq, Ddq);
    if (mod) {
        FZ_RCHECK(f, r, fz_all_finite(frames, nf) && fz_all_finite(coms, nc) && fz_all_finite(cog, 2)
                            && fz_all_finite(points, np),
                  " kinematics: finite for moderate finite q");
        FZ_RCHECK(f, r, fz_all_finite(M, n * n) && fz_all_finite(h, n) && fz_all_finite(Q, n) && fz_all_finite(TU, 2)
                            && fz_all_finite(mom, 3) && fz_all_finite(gr, 3) && fz_all_finite(Qa, n)
                            && fz_all_finite(Dq, n * n) && fz_all_finite(Ddq, n * n),
                  " dynamics: finite for moderate finite inputs");
        for (int i = 0; i < n; ++i) {
            FZ_RCHECK(f, r, M[i * n + i] > IPC_REAL(0.0), "_mass_matrix: positive diagonal");
            for (int j = 0; j < i; ++j) {
                FZ_RCHECK(f, r, IPC_FABS(M[i * n + j] - M[j * n + i]) <= FZ_PLANAR_TOL * (IPC_REAL(1.0) + IPC_FABS(M[i * n + j])),
                          "_mass_matrix: symmetric");
            }
        }
        FZ_RCHECK(f, r, TU[0] >= -FZ_PLANAR_TOL * (IPC_REAL(1.0) + IPC_FABS(TU[0])), "_energy: kinetic energy >= 0");
    }

    check_forward_dynamics(f, r, q, dq, u, mod);
    if (r->linearize_one_in <= 1 || fz_int(f, 0, r->linearize_one_in - 1) == 0) {
        check_linearize(f, r, q, dq, u, mod);
    }
    if (r->extra != NULL) {
        r->extra(f, q, dq, mod);
    }
    free(q), free(dq), free(ddq), free(u), free(frames), free(coms), free(cog), free(points), free(M);
    free(h), free(Q), free(TU), free(mom), free(gr), free(Qa), free(Dq), free(Ddq);
}
