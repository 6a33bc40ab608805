/* Og5InverseDynamicsNative behind the generic shell (og5_model_hooks.h): stateless, direct
 * feedthrough. The outputs are the generated model (og5_model.c) of the current inputs,
 * after the input checks (og5_checks.c); the parameters are checked when they change.
 * Also compiled into the pythonfmu FMU's ctypes model library (og5_checked_evaluate).
 * og5_model_parameters: og5_checks.c's; og5_model_start and og5_model_step: the defaults
 * (og5_default_hooks.c). */
#include "og5_checks.h"
#include "og5_contract.h"
#include "og5_model_hooks.h"
#include "og5_model.h"

int og5_checked_evaluate(const double *u, const double *fp, const double *prm, double *y,
                         char *msg, size_t size)
{
    if (og5_input_problem(u, fp, msg, size))
        return 1;
    og5_evaluate(u, prm, y);
    return 0;
}

const char *og5_model_hash(void) { return OG5_MODEL_HASH; }

int og5_model_outputs(double time, double *v, const double *s, const double *w, int stepping,
                      char *msg, size_t size)
{
    (void)time, (void)s, (void)stepping;
    return og5_checked_evaluate(v, v + OG5_VR_PAR0, w, v + OG5_VR_OUT0, msg, size);
}
