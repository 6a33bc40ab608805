/* Og5Plant behind the generic shell (og5_model_hooks.h): the machine as a plant, actuator
 * efforts in, motion out.
 *
 * Thin hooks over the plant core (og5_fmi.codegen.plant: og5_plant_core.c, included here as
 * og5_plant_core_impl.h, the same C the batch engine compiles): the core solves
 * (M(q) + diag(J)) ddq = Q + dQ tau - h(q, dq) - diag(B) dq over the generated joint-space
 * model and integrates the state x = (q, dq) with classic RK4, checking every stage's state
 * (workspace, singular mass matrix) with messages naming the joint and the time. Here: the
 * core's inputs from the value vector (efforts F_i, T_i and their rates dF_i, dT_i, the
 * tool force, the drive inputs drive_inertia_<joint>, drive_damping_<joint>; the geometry
 * and the joint model's parameters), the refusal of a negative drive input, `sub_steps`
 * RK4 steps per communication step, and the outputs, which follow the state (set by
 * og5_model_start and og5_model_step): the joint motion, and the joint model's task motion,
 * energies, M and h at the state with its accelerations (E_kin, M_ij and h_i: the
 * mechanism's, without the drives). The parameters hook and the mechanism's parameter
 * checks: og5_checks.c's (the start state is checked by og5_model_start, sub_steps' range
 * by the shell).
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "og5_checks.h"
#include "og5_contract.h"
#include "og5_model_hooks.h"
#include "og5_plant_core_impl.h" /* og5_plant_core.c of og5_fmi.codegen (CORE_INCLUDE) */
#include "og5_repr.h"

enum { NX = 2 * OG5_PLANT_NQ };

/* The core's inputs from the value vector v and the joint model's parameters w. */
static og5_plant_in plant_inputs(const double *v, const double *w)
{
    og5_plant_in in;
    in.fp = v + OG5_VR_PAR0;
    in.w = w;
    in.ft = v + OG5_VR_f_tool_x;
    in.Q = v + OG5_VR_F_1;
    in.dQ = v + OG5_VR_dF_1;
    in.J = v + OG5_VR_drive_inertia_rho_1;
    in.B = v + OG5_VR_drive_damping_rho_1;
    return in;
}

/* 1 with "input <name> = <value> <unit> is negative ..." in msg if a drive input is < 0. */
static int drive_problem(const double *v, char *msg, size_t size)
{
    char r[32];
    for (int k = 0; k < 2 * OG5_PLANT_NQ; ++k) {
        const int vr = og5_drive_in[k];
        if (v[vr] < 0.0) {
            snprintf(msg, size, "input %s = %s %s is negative: the drive train reflected to "
                     "the joint has %s >= 0", og5_var_names[vr], og5_repr(v[vr], r),
                     og5_drive_units[k], k < OG5_PLANT_NQ ? "inertia" : "damping");
            return 1;
        }
    }
    return 0;
}

/* The outputs of the state x (at time t, tau after the communication point) under the
 * inputs in v. */
static int set_outputs(const double *x, double *v, const double *w, double t, double tau,
                       char *msg, size_t size)
{
    const og5_plant_in in = plant_inputs(v, w);
    double ddq[OG5_PLANT_NQ], y[OG5_JOINT_NOUTPUT];
    if (og5_plant_accelerations(&in, x, tau, t, ddq, y, msg, size))
        return 1;
    og5_plant_evaluate(&in, x, ddq, y); /* the task accelerations at ddq */
    for (int j = 0; j < OG5_PLANT_NQ; ++j) {
        v[og5_q_out[j]] = x[j];
        v[og5_dq_out[j]] = x[OG5_PLANT_NQ + j];
        v[og5_ddq_out[j]] = ddq[j];
    }
    for (int k = 0; k < OG5_NFROM_MODEL; ++k)
        v[og5_from_model[k][0]] = y[og5_from_model[k][1]];
    return 0;
}

int og5_model_start(double *v, double *s, const double *w, char *msg, size_t size)
{
    if (og5_nonfinite_input(v, msg, size) || drive_problem(v, msg, size))
        return 1;
    double x[NX];
    for (int m = 0; m < NX; ++m)
        x[m] = v[OG5_VR_PAR0 + og5_start_fp[m]];
    if (set_outputs(x, v, w, NAN, 0.0, msg, size)) /* the shell's line: the start time */
        return 1;
    memcpy(s, x, sizeof x);
    return 0;
}

int og5_model_step(double time, double h, double *v, double *s, const double *w, char *msg,
                   size_t size)
{
    if (og5_nonfinite_input(v, msg, size) || drive_problem(v, msg, size))
        return 1;
    const og5_plant_in in = plant_inputs(v, w);
    double x[NX];
    memcpy(x, s, sizeof x);
    const int n = (int)v[OG5_VR_PAR0 + OG5_FP_sub_steps];
    if (og5_plant_rk4(&in, time, h, n, x, msg, size) ||
        set_outputs(x, v, w, time + h, h, msg, size))
        return 1;
    memcpy(s, x, sizeof x);
    return 0;
}
