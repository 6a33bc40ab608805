/* Og5TrajectoryNative behind the generic shell (og5_model_hooks.h): the test trajectories
 * as a source, no inputs, no state but the time.
 *
 * The generated trajectory source (og5_trajectory.c, og5_fmi.codegen.trajectory) gives the
 * task motion and the joint reference at one time from the parameters, which are its prm
 * (the FMU's parameters are in prm order). Its og5_trajectory_check holds the parameter
 * rules with the Python classes' messages. It does not check reachability: a pose out of
 * the workspace makes the joint values non-finite, caught here per output. The outputs are
 * those at the current time: at the start before step mode, at t + h after a step.
 * og5_model_start: the default (og5_default_hooks.c).
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "og5_contract.h"
#include "og5_model_hooks.h"
#include "og5_repr.h"
#include "og5_trajectory.h"

#if OG5_FMU_NOUT != OG5_TRAJ_NOUTPUT || OG5_FMU_NPAR != OG5_TRAJ_NPARAM
#error "the FMU's variables are not the generated trajectory source's"
#endif

/* Evaluate at `time` into the outputs of v, unless an output is not finite. */
static int evaluate_at(double time, double *v, char *msg, size_t size)
{
    double y[OG5_TRAJ_NOUTPUT];
    og5_trajectory_evaluate(time, v + OG5_VR_PAR0, y);
    for (int k = 0; k < OG5_TRAJ_NOUTPUT; ++k) {
        if (!isfinite(y[k])) {
            char r[32];
            snprintf(msg, size,
                     "output %s = %s at t = %.9g s: the path leaves the workspace (pose out "
                     "of reach of the legs or the wrist)", og5_var_names[OG5_VR_OUT0 + k],
                     og5_repr(y[k], r), time);
            return 1;
        }
    }
    memcpy(v + OG5_VR_OUT0, y, sizeof y);
    return 0;
}

int og5_model_parameters(const double *v, double *w, char *msg, size_t size)
{
    (void)w; /* the parameters are the generated source's prm as they are */
    return og5_trajectory_check(v + OG5_VR_PAR0, msg, size) != 0;
}

int og5_model_outputs(double time, double *v, const double *s, const double *w, int stepping,
                      char *msg, size_t size)
{
    (void)s, (void)w, (void)stepping;
    return evaluate_at(time, v, msg, size);
}

int og5_model_step(double time, double h, double *v, double *s, const double *w, char *msg,
                   size_t size)
{
    (void)s, (void)w;
    return evaluate_at(time + h, v, msg, size); /* a source: outputs at the step's end */
}
