/* Og5InverseDynamicsJoint behind the generic shell (og5_model_hooks.h): the mechanism in
 * joint space, stateless, direct feedthrough.
 *
 * The generated model (og5_joint_model.c, og5_fmi.codegen.source.trace_joint) maps the joint
 * motion through the closed-form forward kinematics into the inverse dynamics. The input
 * rules: every input finite; the forward kinematics (og5_fk_constraints.h: rho_i > 0, the
 * legs close, the working mode); then the task-space rules of og5_constraints.h on the pose
 * the joints give (reach, stroke, wrist singularity and range), all generated from
 * og5_fmi.model.constraints. This file holds the order and the messages, which name the
 * joint inputs. The parameters and their checks are Og5InverseDynamicsNative's (og5_checks.c).
 * og5_model_parameters: og5_checks.c's; og5_model_start and og5_model_step: the defaults
 * (og5_default_hooks.c).
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "og5_checks.h"
#include "og5_contract.h"
#include "og5_model_hooks.h"
#include "og5_joint_model.h"
#include "og5_model.h"
#include "og5_constraints.h"
#include "og5_fk_constraints.h"

#ifndef M_PI
#define M_PI 3.14159265358979323846
#endif

#define RHO(u) (u)[OG5_JOINT_IN_rho_1], (u)[OG5_JOINT_IN_rho_2], (u)[OG5_JOINT_IN_rho_3]

static int fk_problem(const double *u, const double *fp, char *msg, size_t size)
{
    double m[OG5_NFK];
    og5_fk_margins(u, fp, m);
    const int k = og5_fk_first_violation(m);
    if (k < 0)
        return 0;
    const int i = og5_fk_index[k];
    switch (og5_fk_rule[k]) {
    case OG5_RULE_fk_positive:
        snprintf(msg, size, "input rho_%d = %.9g m: the forward kinematics needs rho_i > 0", i,
                 m[k]);
        break;
    case OG5_RULE_fk_close:
        snprintf(msg, size,
                 "inputs rho_1, rho_2, rho_3 = (%.9g, %.9g, %.9g) m: the legs cannot close "
                 "(forward kinematics discriminant = %.6g < 0)", RHO(u), m[k]);
        break;
    default: /* OG5_RULE_fk_mode */
        snprintf(msg, size,
                 "inputs rho_1, rho_2, rho_3 = (%.9g, %.9g, %.9g) m: pose not in the working "
                 "mode (rho_%d - p_%c = %.6g m <= 0)", RHO(u), i, "xyz"[i - 1], m[k]);
        break;
    }
    return 1;
}

/* The task-space rules on the pose the joints give (ut: task inputs, OG5_IN_* order). */
static int pose_problem(const double *u, const double *ut, const double *fp, char *msg,
                        size_t size)
{
    double m[OG5_NCONSTRAINT], q[OG5_NCONSTRAINT];
    og5_input_margins(ut, fp, m, q);
    const int k = og5_first_violation(m);
    if (k < 0)
        return 0;
    const int i = og5_constraint_index[k];
    const double deg = 180.0 / M_PI;
    const double th1 = u[OG5_JOINT_IN_theta_1], th2 = u[OG5_JOINT_IN_theta_2];
    char r1[32], r2[32];
    switch (og5_constraint_rule[k]) {
    case OG5_RULE_reach:
        snprintf(msg, size,
                 "inputs rho_1, rho_2, rho_3 = (%.9g, %.9g, %.9g) m: pose out of reach of leg "
                 "%d (%s = %.6g m^2 <= 0)", RHO(u), i, og5_constraint_bounds[k], q[k]);
        break;
    case OG5_RULE_stroke_min:
    case OG5_RULE_stroke_max:
        snprintf(msg, size, "input rho_%d = %.9g m outside the stroke [%s, %s] m", i,
                 u[OG5_JOINT_IN_rho_1 + i - 1], og5_repr(fp[OG5_FP_rho_min], r1),
                 og5_repr(fp[OG5_FP_rho_max], r2));
        break;
    case OG5_RULE_unit:
        snprintf(msg, size,
                 "inputs theta_1, theta_2 = (%.9g, %.9g) rad: |v| = %.12g differs from 1 by "
                 "more than %g", th1, th2, q[k], OG5_UNIT_TOL);
        break;
    case OG5_RULE_singular:
        snprintf(msg, size,
                 "inputs theta_1 = %.9g rad, theta_2 = %.9g rad: wrist singular (v parallel "
                 "to e%d)", th1, th2, i);
        break;
    default: /* OG5_RULE_range */
        snprintf(msg, size,
                 "input theta_%d = %.9g rad (%.6g deg) outside the wrist range +-%.6g deg", i,
                 i == 1 ? th1 : th2, (i == 1 ? th1 : th2) * deg, fp[OG5_FP_wrist_range] * deg);
        break;
    }
    return 1;
}

int og5_model_outputs(double time, double *v, const double *s, const double *w, int stepping,
                      char *msg, size_t size)
{
    (void)time, (void)s, (void)stepping;
    const double *u = v, *fp = v + OG5_VR_PAR0;
    char r[32];
    for (int k = 0; k < OG5_FMU_NIN; ++k) { /* the finiteness rule, first */
        if (!isfinite(u[k])) {
            snprintf(msg, size, "input %s = %s is not finite", og5_var_names[k],
                     og5_repr(u[k], r));
            return 1;
        }
    }
    if (fk_problem(u, fp, msg, size))
        return 1;
    double y[OG5_JOINT_NOUTPUT], ut[OG5_NINPUT];
    og5_joint_evaluate(u, w, y);
    for (int k = 0; k < OG5_IN_f_tool_x; ++k) /* p, dp, ddp, v, dv, ddv in task order */
        ut[k] = y[OG5_JOINT_OUT_p_x + k];
    for (int k = 0; k < 3; ++k)
        ut[OG5_IN_f_tool_x + k] = u[OG5_JOINT_IN_f_tool_x + k];
    if (pose_problem(u, ut, fp, msg, size))
        return 1;
    memcpy(v + OG5_VR_OUT0, y, sizeof y);
    return 0;
}
