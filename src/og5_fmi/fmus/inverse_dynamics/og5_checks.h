/* Input and parameter checks of the Orthoglide 5-axis inverse dynamics (og5-fmi).
 *
 * The C twin of og5_fmi.fmi.contract.input_problem / parameter_problem: the generated model
 * (og5_model.c) has no checks; the input rules are generated from og5_fmi.model.constraints
 * (og5_constraints.h), the messages and the parameter checks are written by hand and
 * tested against the Python side (tests/test_native.py, tests/test_constraints.py).
 * fp: FMU parameters in contract.PARAMETERS order; u: inputs in contract.INPUTS order.
 * og5_checks.c also defines the parameters hook og5_model_parameters (og5_model_hooks.h)
 * of both FMUs that compile it (Og5InverseDynamicsNative, Og5InverseDynamicsJoint).
 */
#ifndef OG5_CHECKS_H
#define OG5_CHECKS_H
#include <stddef.h>

#include "og5_repr.h"

/* Model parameters (og5_fmi.dynamics.PARAM_NAMES order) from the FMU parameters. */
void og5_model_params(const double *fp, double *prm);

/* 0 if the inputs are valid, else 1 with the reason in msg (NUL-terminated). */
int og5_input_problem(const double *u, const double *fp, char *msg, size_t size);

/* 0 if the FMU parameters are valid, else 1 with the reason in msg. */
int og5_parameter_problem(const double *fp, char *msg, size_t size);

/* Checks the inputs, then evaluates the model into y (left unchanged on a problem).
 * Returns 0 on success, 1 on bad inputs (reason in msg). One call per step for ctypes.
 * Defined with Og5InverseDynamicsNative's shell hooks (og5_inverse_fmu.c). */
int og5_checked_evaluate(const double *u, const double *fp, const double *prm, double *y,
                         char *msg, size_t size);

/* og5_fmi.codegen.model_hash of the compiled model (OG5_MODEL_HASH; og5_inverse_fmu.c). */
const char *og5_model_hash(void);

#endif
