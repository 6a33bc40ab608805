/* The plant's numerics (og5_fmi.codegen.plant): the forward dynamics of the mechanism with
 * the drives' reflected inertia and damping, and their RK4 integration, independent of any
 * FMU value vector. Compiled into Og5Plant's hooks (og5_plant_fmu.c includes it as
 * og5_plant_core_impl.h) and into a batch translation unit beside the batch library
 * (og5_fmi.codegen.plant.plant_core_sources: one source for both).
 *
 * The includer defines, before including this file, the geometry indices OG5_FP_L,
 * OG5_FP_rho_min, OG5_FP_rho_max, OG5_FP_wrist_range (where og5_plant_in.fp holds them:
 * FMU parameters, or og5_batch.h's GEOMETRY_PARAMETERS order) and provides og5_repr
 * (og5_repr.c of the FMU sources, the shells' helper quoting values as Python does).
 *
 * Physics: at the state x = (q, dq) [10] the generated joint-space model (og5_joint_model.c,
 * og5_fmi.codegen.source.trace_joint) evaluated at (q, dq, ddq = 0, ft) gives the mass
 * matrix M(q) (its outputs M_ij) and the bias efforts h(q, dq) (h_i); with the drive train
 * reflected to each joint, inertia J_i [kg | kg.m2] and viscous damping B_i [N.s/m |
 * N.m.s/rad] (J = N^2 J_mt / kappa, B = N^2 b / kappa for a rigid transmission), the joint
 * accelerations solve
 *     (M(q) + diag(J)) ddq = Q(t) - h(q, dq) - diag(B) dq
 * by a 5x5 Cholesky factorisation (a pivot not above OG5_PLANT_PIVOT_RTOL of its diagonal
 * entry is refused as singular). Over a step the efforts ramp, Q(t0 + tau) = Q + dQ tau; the
 * tool force, J and B are held. Every evaluation first checks the state: the forward
 * kinematics' rules (og5_fk_constraints.h), then the task-space rules on the pose
 * (og5_constraints.h: reach, stroke, unit axis, wrist singularity and range); a violation
 * returns 1 with a message naming the joint and `at` (the time, or the start state).
 *
 * API (og5_plant_core.h):
 *   og5_plant_accelerations(in, x, tau, t, ddq, y, msg, size): ddq [5] at x under the
 *       efforts at tau after the step's start (t: the time of x, for messages; NaN: "in
 *       the start state"); y [OG5_JOINT_NOUTPUT]: the joint model's outputs at (x, ddq = 0).
 *   og5_plant_evaluate(in, x, ddq, y): the joint model's outputs at (x, ddq) (the task
 *       accelerations, energies ...), no checks.
 *   og5_plant_rk4(in, t0, h, n, x, msg, size): classic RK4 over [t0, t0 + h] in n equal
 *       steps, x [10] updated in place (left as it was when a stage fails).
 * Each returns 0, or 1 with the reason in msg (NUL-terminated, < size).
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "og5_joint_model.h"
#include "og5_model.h"
#include "og5_constraints.h"
#include "og5_fk_constraints.h"
#include "og5_plant_core.h"
#include "og5_repr.h"

#if !defined(OG5_FP_L) || !defined(OG5_FP_rho_min) || !defined(OG5_FP_rho_max) || \
    !defined(OG5_FP_wrist_range)
#error "og5_plant_core: define OG5_FP_L, OG5_FP_rho_min, OG5_FP_rho_max, OG5_FP_wrist_range"
#endif

#define OG5_PLANT_NX (2 * OG5_PLANT_NQ)

/* The joint model's input u for the state x = (q, dq), accelerations ddq (NULL: 0) and the
 * tool force ft. */
static void og5_plant_pack(const double *x, const double *ddq, const double *ft, double *u)
{
    for (int j = 0; j < OG5_PLANT_NQ; ++j) {
        u[og5_plant_q_in[j]] = x[j];
        u[og5_plant_dq_in[j]] = x[OG5_PLANT_NQ + j];
        u[og5_plant_ddq_in[j]] = ddq ? ddq[j] : 0.0;
    }
    for (int k = 0; k < 3; ++k)
        u[OG5_JOINT_IN_f_tool_x + k] = ft[k];
}

/* 1 with the reason in msg if the legs of q cannot close (the forward kinematics). */
static int og5_plant_fk_problem(const double *u, const double *fp, const char *at, char *msg,
                                size_t size)
{
    double m[OG5_NFK];
    og5_fk_margins(u, fp, m);
    const int k = og5_fk_first_violation(m);
    if (k < 0)
        return 0;
    const int i = og5_fk_index[k];
    const double r1 = u[OG5_JOINT_IN_rho_1], r2 = u[OG5_JOINT_IN_rho_2],
                 r3 = u[OG5_JOINT_IN_rho_3];
    if (og5_fk_rule[k] == OG5_RULE_fk_positive)
        snprintf(msg, size, "joint rho_%d = %.9g m %s left the workspace: the forward "
                 "kinematics needs rho_i > 0", i, m[k], at);
    else if (og5_fk_rule[k] == OG5_RULE_fk_close)
        snprintf(msg, size, "joints rho_1, rho_2, rho_3 = (%.9g, %.9g, %.9g) m %s left the "
                 "workspace: the legs cannot close (forward kinematics discriminant = %.6g "
                 "< 0)", r1, r2, r3, at, m[k]);
    else
        snprintf(msg, size, "joint rho_%d %s left the workspace: the pose (rho = (%.9g, "
                 "%.9g, %.9g) m) is not in the working mode (rho_%d - p_%c = %.6g m <= 0)", i,
                 at, r1, r2, r3, i, "xyz"[i - 1], m[k]);
    return 1;
}

/* 1 with the reason in msg if the pose of the model's outputs y breaks a task-space rule
 * (reach, stroke, wrist singularity and range); x: the state. */
static int og5_plant_pose_problem(const double *x, const double *y, const double *fp,
                                  const char *at, char *msg, size_t size)
{
    double ut[OG5_NINPUT], m[OG5_NCONSTRAINT], q[OG5_NCONSTRAINT];
    for (int k = 0; k < OG5_IN_f_tool_x; ++k) /* p, dp, ddp, v, dv, ddv in task order */
        ut[k] = y[OG5_JOINT_OUT_p_x + k];
    for (int k = 0; k < 3; ++k)
        ut[OG5_IN_f_tool_x + k] = 0.0;
    og5_input_margins(ut, fp, m, q);
    const int k = og5_first_violation(m);
    if (k < 0)
        return 0;
    const int i = og5_constraint_index[k];
    const double deg = 180.0 / 3.14159265358979323846;
    char r1[32], r2[32];
    switch (og5_constraint_rule[k]) {
    case OG5_RULE_reach:
        snprintf(msg, size, "joint rho_%d = %.9g m %s left the workspace: pose out of reach "
                 "of leg %d (%s = %.6g m^2 <= 0)", i, x[i - 1], at, i,
                 og5_constraint_bounds[k], q[k]);
        break;
    case OG5_RULE_stroke_min:
    case OG5_RULE_stroke_max:
        snprintf(msg, size, "joint rho_%d = %.9g m %s left the stroke [%s, %s] m", i,
                 x[i - 1], at, og5_repr(fp[OG5_FP_rho_min], r1),
                 og5_repr(fp[OG5_FP_rho_max], r2));
        break;
    case OG5_RULE_unit:
        snprintf(msg, size, "joints theta_1, theta_2 = (%.9g, %.9g) rad %s: |v| = %.12g "
                 "differs from 1 by more than %g", x[3], x[4], at, q[k],
                 OG5_PLANT_UNIT_TOL);
        break;
    case OG5_RULE_singular:
        snprintf(msg, size, "joints theta_1 = %.9g rad, theta_2 = %.9g rad %s: wrist "
                 "singular (v parallel to e%d)", x[3], x[4], at, i);
        break;
    default: /* OG5_RULE_range */
        snprintf(msg, size, "joint theta_%d = %.9g rad (%.6g deg) %s left the wrist range "
                 "+-%.6g deg", i, x[2 + i], x[2 + i] * deg, at,
                 fp[OG5_FP_wrist_range] * deg);
        break;
    }
    return 1;
}

/* Solve A a = b (A symmetric, 5x5, overwritten by its Cholesky factor) into b; 1 with the
 * reason in msg if a pivot is not above OG5_PLANT_PIVOT_RTOL of its diagonal entry. */
static int og5_plant_cholesky_solve(double A[OG5_PLANT_NQ][OG5_PLANT_NQ], double *b,
                                    const char *at, char *msg, size_t size)
{
    for (int j = 0; j < OG5_PLANT_NQ; ++j) {
        const double diag = A[j][j];
        double d = diag;
        for (int k = 0; k < j; ++k)
            d -= A[j][k] * A[j][k];
        if (!(d > OG5_PLANT_PIVOT_RTOL * fabs(diag))) {
            snprintf(msg, size, "mass matrix singular %s: its Cholesky pivot of joint %s "
                     "is %.6g %s (M_%d%d = %.6g %s): check the masses and inertias", at,
                     og5_plant_joint_names[j], d, og5_plant_mass_units[j], j + 1, j + 1,
                     diag, og5_plant_mass_units[j]);
            return 1;
        }
        A[j][j] = sqrt(d);
        for (int i = j + 1; i < OG5_PLANT_NQ; ++i) {
            double s = A[i][j];
            for (int k = 0; k < j; ++k)
                s -= A[i][k] * A[j][k];
            A[i][j] = s / A[j][j];
        }
    }
    for (int i = 0; i < OG5_PLANT_NQ; ++i) { /* L z = b */
        for (int k = 0; k < i; ++k)
            b[i] -= A[i][k] * b[k];
        b[i] /= A[i][i];
    }
    for (int i = OG5_PLANT_NQ - 1; i >= 0; --i) { /* L^T a = z */
        for (int k = i + 1; k < OG5_PLANT_NQ; ++k)
            b[i] -= A[k][i] * b[k];
        b[i] /= A[i][i];
    }
    return 0;
}

int og5_plant_accelerations(const og5_plant_in *in, const double *x, double tau, double t,
                            double *ddq, double *y, char *msg, size_t size)
{
    double u[OG5_JOINT_NINPUT], A[OG5_PLANT_NQ][OG5_PLANT_NQ];
    char at[48];
    if (isnan(t))
        snprintf(at, sizeof at, "in the start state");
    else
        snprintf(at, sizeof at, "at t = %.9g s", t);
    og5_plant_pack(x, NULL, in->ft, u);
    if (og5_plant_fk_problem(u, in->fp, at, msg, size))
        return 1;
    og5_joint_evaluate(u, in->w, y);
    if (og5_plant_pose_problem(x, y, in->fp, at, msg, size))
        return 1;
    for (int i = 0; i < OG5_PLANT_NQ; ++i) {
        for (int j = 0; j < OG5_PLANT_NQ; ++j)
            A[i][j] = y[og5_plant_mass_out[i][j]];
        A[i][i] += in->J[i];
        ddq[i] = in->Q[i] + in->dQ[i] * tau - y[og5_plant_bias_out[i]]
                 - in->B[i] * x[OG5_PLANT_NQ + i];
    }
    return og5_plant_cholesky_solve(A, ddq, at, msg, size);
}

void og5_plant_evaluate(const og5_plant_in *in, const double *x, const double *ddq, double *y)
{
    double u[OG5_JOINT_NINPUT];
    og5_plant_pack(x, ddq, in->ft, u);
    og5_joint_evaluate(u, in->w, y);
}

/* dx/dt = (dq, ddq) at x (time t0 + tau) into k. */
static int og5_plant_derivative(const og5_plant_in *in, const double *x, double t0,
                                double tau, double *k, char *msg, size_t size)
{
    double y[OG5_JOINT_NOUTPUT];
    memcpy(k, x + OG5_PLANT_NQ, OG5_PLANT_NQ * sizeof *k);
    return og5_plant_accelerations(in, x, tau, t0 + tau, k + OG5_PLANT_NQ, y, msg, size);
}

int og5_plant_rk4(const og5_plant_in *in, double t0, double h, int n, double *x, char *msg,
                  size_t size)
{
    const double hs = h / n;
    const double a[3] = {0.5, 0.5, 1.0}; /* the stages' fractions of hs */
    double k[4][OG5_PLANT_NX], xt[OG5_PLANT_NX], xs[OG5_PLANT_NX];
    memcpy(xs, x, sizeof xs);
    for (int i = 0; i < n; ++i) {
        const double tau = i * hs;
        if (og5_plant_derivative(in, xs, t0, tau, k[0], msg, size))
            return 1;
        for (int s = 0; s < 3; ++s) {
            for (int m = 0; m < OG5_PLANT_NX; ++m)
                xt[m] = xs[m] + a[s] * hs * k[s][m];
            if (og5_plant_derivative(in, xt, t0, tau + a[s] * hs, k[s + 1], msg, size))
                return 1;
        }
        for (int m = 0; m < OG5_PLANT_NX; ++m)
            xs[m] += hs / 6.0 * (k[0][m] + 2.0 * k[1][m] + 2.0 * k[2][m] + k[3][m]);
    }
    memcpy(x, xs, sizeof xs);
    return 0;
}
