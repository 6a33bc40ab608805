/* The default model hooks (og5_model_hooks.h) of a model without state, written once.
 *
 * Compiled into a native FMU whose spec names them (og5_fmi.fmi.native.NativeSpec's
 * default_hooks), which defines their switches in og5_contract.h:
 *
 *   OG5_DEFAULT_START  og5_model_start: no state to set from the inputs;
 *   OG5_DEFAULT_STEP   og5_model_step: nothing to advance; the outputs stay those of the
 *                      inputs at the step start (direct feedthrough, evaluated before).
 *
 * A model with state (or a source whose outputs follow the time) writes its own.
 */
#include "og5_contract.h"
#include "og5_model_hooks.h"

#if !defined(OG5_DEFAULT_START) && !defined(OG5_DEFAULT_STEP)
#error "og5_default_hooks.c compiled without OG5_DEFAULT_START or OG5_DEFAULT_STEP"
#endif

#ifdef OG5_DEFAULT_START
int og5_model_start(double *v, double *s, const double *w, char *msg, size_t size)
{
    (void)v, (void)s, (void)w, (void)msg, (void)size;
    return 0; /* no state */
}
#endif

#ifdef OG5_DEFAULT_STEP
int og5_model_step(double time, double h, double *v, double *s, const double *w, char *msg,
                   size_t size)
{
    (void)time, (void)h, (void)v, (void)s, (void)w, (void)msg, (void)size;
    return 0; /* the outputs belong to the inputs at the step start (evaluated before) */
}
#endif
