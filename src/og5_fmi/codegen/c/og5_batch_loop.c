/* The batch closed-loop engine's master loop (og5_fmi.codegen.batch): the loop of
 * og5_fmi.cosim.master.master_loop written once more in C over the drive bank, the forward
 * kinematics and the mechanism model. Kept as C, compiled as one translation unit with the
 * generated og5_batch.h (the includes of the generated sources, the result macros and the
 * og5_batch_run struct of og5_fmi.codegen.batch.RUN_FIELDS), so gcc inlines them here.
 * Compiled with -ffp-contract=off (bit for bit with the Python drive step).
 *
 * One step of the loop is og5_batch_step (the row, the tracking check, the predictor, the
 * corrector's efforts, the committed drive step): the whole-run loop og5_batch_runs calls
 * it per step, and so does the Og5ClosedLoop FMU (og5_fmi.fmus.closed_loop), which includes
 * this file with OG5_BATCH_STEPS_ONLY defined (the steps without the whole-run loop, its
 * clock and the entry points for ctypes). */
#ifndef OG5_BATCH_STEPS_ONLY
#define _POSIX_C_SOURCE 199309L
#endif
#include "og5_batch.h"

#define OG5_NCHAN 10
#define OG5_NCOL (1 + 5 * OG5_NCHAN)
#define RES(buf, name) ((buf) + OG5_RES_##name * 5)

/* The master loop of og5_fmi.cosim.master.master_loop over the drive bank, the same
 * operations in the same order (see there for the coupling), cut at the mechanism's
 * evaluations so that an FMU called from Python can take the model's place: per step k,
 * og5_batch_inputs(r, 0, u) -> mechanism efforts Q -> og5_batch_sample(r, k, Q); with the
 * corrector og5_batch_inputs(r, 1, u) -> efforts Qp; then og5_batch_commit(r, k, Qp).
 * With r->u set, og5_batch_sample writes the predicted inputs there and og5_batch_commit
 * the next committed ones (two calls fewer per step from Python).
 * r->com holds the committed drive results (at rest: q0, zeros and the rest torque),
 * r->pred the predictor's. */

/* The drives at rest: the committed results of "step -1". */
void og5_batch_begin(og5_batch_run *r)
{
    memset(r->com, 0, sizeof r->com);
    for (int i = 0; i < 5; ++i) {
        RES(r->com, q)[i] = r->q0[i];
        RES(r->com, w)[i] = r->drive[i].w;
        RES(r->com, tq)[i] = r->drive[i].tq;
        RES(r->com, current)[i] = r->drive[i].tq / r->drive[i].kt;
    }
    r->status = OG5_DONE, r->k_done = 0;
}

/* The mechanism's 21 inputs (task motion and tool force) for the committed (predicted =
 * 0) or the predicted joint motion. */
void og5_batch_inputs(og5_batch_run *r, int predicted, double *u)
{
    const double *b = predicted ? r->pred : r->com;
    const double *ft = r->tool;
    og5_task_row(RES(b, q), RES(b, dq), RES(b, ddq), r->L, u);
    if (r->tools) {  /* a force profile: the row of the step (the predicted: the next) */
        long long kk = r->k_done + predicted;
        if (kk > r->n - 1)
            kk = r->n - 1;
        ft = r->tools + 3 * kk;
    }
    u[18] = ft[0], u[19] = ft[1], u[20] = ft[2];
}

/* Step k with the efforts Q[5] of the committed motion, its references refs (15: q_ref,
 * dq_ref, ddq_ref) and its result row (OG5_NCOL): the row, the tracking check, the held
 * remainders and (corrector) the predictor step. 0, or 1 when diverged. */
static int og5_sample_row(og5_batch_run *r, long long k, const double *refs, const double *Q,
                          double *row)
{
    const double *b = r->com;
    row[0] = (double)k * r->dt;
    for (int i = 0; i < 5; ++i) {
        const double q = RES(b, q)[i], ddq = RES(b, ddq)[i];
        const double err = refs[i] - q;
        if (!(fabs(err) <= r->limit[i])) {
            r->status = OG5_DIVERGED, r->axis = i, r->err = err;
            return 1;
        }
        double *c = row + 1 + i * OG5_NCHAN;
        c[0] = refs[i], c[1] = q, c[2] = err, c[3] = RES(b, dq)[i], c[4] = ddq;
        c[5] = RES(b, w)[i], c[6] = RES(b, tq)[i], c[7] = RES(b, current)[i];
        c[9] = Q[i];
        r->f[i] = Q[i] - r->lumped[i] * ddq;
    }
    if (r->corrector) {
        og5_drives_step(5, r->drive, refs, r->f, r->pred, 0);
        if (r->u)
            og5_batch_inputs(r, 1, r->u);
    }
    return 0;
}

/* End of step k: (corrector) the mean remainder with the efforts Qp[5] of the predicted
 * motion, the committed drive step, the voltages of the row. */
static void og5_commit_row(og5_batch_run *r, long long k, const double *refs,
                           const double *Qp, double *row)
{
    if (r->corrector)
        for (int i = 0; i < 5; ++i)
            r->f[i] = 0.5 * (r->f[i] + Qp[i] - r->lumped[i] * RES(r->pred, ddq)[i]);
    og5_drives_step(5, r->drive, refs, r->f, r->com, 1);
    for (int i = 0; i < 5; ++i)
        row[1 + i * OG5_NCHAN + 8] = RES(r->com, voltage)[i];
    r->k_done = k + 1;
    if (r->u)
        og5_batch_inputs(r, 0, r->u);
}

/* The model's efforts for og5_batch_inputs(r, predicted), plus the disturbance r->dist:
 * the FMU's input checks (finite, then the generated rules) and the model. 0 on success;
 * else 1 with the refused inputs in r->bad. */
static int og5_efforts(og5_batch_run *r, int predicted, double *Q)
{
    double u[OG5_NINPUT], y[OG5_NOUTPUT];
    og5_batch_inputs(r, predicted, u);
    int bad = 0;
    for (int k = 0; k < OG5_NINPUT; ++k)
        bad |= !isfinite(u[k]);
    if (!bad) {
        double m[OG5_NCONSTRAINT], q[OG5_NCONSTRAINT];
        og5_input_margins(u, r->geo, m, q);
        bad = og5_first_violation(m) >= 0;
    }
    if (bad) {
        memcpy(r->bad, u, sizeof r->bad);
        r->status = OG5_INPUTS;
        return 1;
    }
    og5_evaluate(u, r->prm, y);
    for (int i = 0; i < 5; ++i)
        Q[i] = y[og5_q_out[i]] + r->dist[i];
    return 0;
}

/* One step k of the loop from the efforts Q[5] of the committed motion (og5_efforts(r, 0,
 * Q)), with the step's references refs[15] and result row (OG5_NCOL doubles): the row, the
 * tracking check, the predictor, its efforts and the committed step. 0 on success, else 1
 * (r->status: diverged, or the predicted motion's inputs refused). */
static int og5_batch_step(og5_batch_run *r, long long k, const double *refs, const double *Q,
                          double *row)
{
    double Qp[5] = {0.0, 0.0, 0.0, 0.0, 0.0};
    if (og5_sample_row(r, k, refs, Q, row))
        return 1;
    if (r->corrector && og5_efforts(r, 1, Qp))
        return 1;
    og5_commit_row(r, k, refs, Qp, row);
    return 0;
}

#ifndef OG5_BATCH_STEPS_ONLY
size_t og5_batch_run_size(void) { return sizeof(og5_batch_run); }

/* og5_sample_row and og5_commit_row on the run's own arrays (r->refs, r->out), for a
 * caller that evaluates the mechanism itself (og5_fmi.cosim.compiled.fmu_loop). */
int og5_batch_sample(og5_batch_run *r, long long k, const double *Q)
{
    return og5_sample_row(r, k, r->refs + 15 * k, Q, r->out + OG5_NCOL * k);
}

void og5_batch_commit(og5_batch_run *r, long long k, const double *Qp)
{
    og5_commit_row(r, k, r->refs + 15 * k, Qp, r->out + OG5_NCOL * k);
}

static double og5_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* The plant coupling (og5_fmi.cosim.plant_loop, the same operations in the same order): the
 * drives in torque mode around the plant core's forward dynamics (og5_plant_core.c). r->x
 * is the plant's state, r->pterm the drive terms held over a step (N/kappa, N^2 J_mt/kappa,
 * N^2 b/kappa; at rest from og5_fmi.cosim.plant_loop.plant_start). The tool force of a
 * step's row evaluation is that of the step just taken (as the plant FMU's outputs are). */

/* Step 1 and the row k: the accelerations under the held drive terms (into Q, dQ: the
 * arrays in->Q, in->dQ point to), the mechanism's efforts F = M ddq + h; 0, or 1 (diverged,
 * or the plant refused the state). */
static int og5_plant_row(og5_batch_run *r, og5_plant_in *in, double *Q, double *dQ,
                         long long k, const double *refs, double *F, double *ddq, double *row)
{
    double y[OG5_JOINT_NOUTPUT];
    const double t = (double)k * r->dt;
    for (int i = 0; i < 5; ++i)
        Q[i] = r->pterm[i] * r->drive[i].tq, dQ[i] = 0.0;
    in->J = r->pterm + 5, in->B = r->pterm + 10;
    if (og5_plant_accelerations(in, r->x, 0.0, t, ddq, y, (char *)r->msg, OG5_MESSAGE_SIZE)) {
        r->status = OG5_PLANT;
        return 1;
    }
    row[0] = t;
    for (int i = 0; i < 5; ++i) {
        double s = 0.0;
        for (int j = 0; j < 5; ++j)
            s += y[og5_plant_mass_out[i][j]] * ddq[j];
        F[i] = s + y[og5_plant_bias_out[i]];
        const double q = r->x[i], dq = r->x[5 + i], err = refs[i] - q;
        if (!(fabs(err) <= r->limit[i])) {
            r->status = OG5_DIVERGED, r->axis = i, r->err = err;
            return 1;
        }
        const og5_drive *d = r->drive + i;
        double *c = row + 1 + i * OG5_NCHAN;
        c[0] = refs[i], c[1] = q, c[2] = err, c[3] = dq, c[4] = ddq[i];
        c[5] = d->n * dq, c[6] = d->tq, c[7] = d->tq / d->kt, c[9] = F[i];
    }
    return 0;
}

/* Steps 2 and 3 of row k: the drives' torque-mode steps (their ramps into Q, dQ, which
 * in->Q, in->dQ point to), the plant's step over dt, the voltages of the row; 0, or 1 when
 * the plant refused a stage. */
static int og5_plant_advance(og5_batch_run *r, og5_plant_in *in, double *Q, double *dQ,
                             long long k, const double *refs, const double *F,
                             const double *ddq, double *row)
{
    double out[OG5_NTORQUE];
    for (int i = 0; i < 5; ++i) {
        og5_drive *d = r->drive + i;
        d->th = d->n * r->x[i], d->w = d->n * r->x[5 + i];
        og5_drive_torque(d, refs[i], refs[5 + i], refs[10 + i], F[i] - d->m_load * ddq[i],
                         out);
        Q[i] = out[OG5_TORQUE_effort], dQ[i] = out[OG5_TORQUE_effort_rate];
        r->pterm[i] = d->n / out[OG5_TORQUE_kappa];
        r->pterm[5 + i] = out[OG5_TORQUE_inertia], r->pterm[10 + i] = out[OG5_TORQUE_damping];
    }
    in->ft = r->tools ? r->tools + 3 * k : r->tool;
    if (og5_plant_rk4(in, (double)k * r->dt, r->dt, 1, r->x, (char *)r->msg,
                      OG5_MESSAGE_SIZE)) {
        r->status = OG5_PLANT;
        return 1;
    }
    for (int i = 0; i < 5; ++i)
        row[1 + i * OG5_NCHAN + 8] = og5_drive_voltage(r->drive + i, r->drive[i].n * r->x[5 + i],
                                                       r->drive[i].tq);
    return 0;
}

static void og5_plant_one(og5_batch_run *r)
{
    double F[5], ddq[5], Q[5], dQ[5];
    og5_plant_in in = {r->geo, r->prm, r->tools ? r->tools : r->tool, Q, dQ, NULL, NULL};
    r->status = OG5_DONE, r->k_done = 0;
    for (long long k = 0; k < r->n; ++k) {
        const double *refs = r->refs + 15 * k;
        double *row = r->out + OG5_NCOL * k;
        if (og5_plant_row(r, &in, Q, dQ, k, refs, F, ddq, row)) {
            /* the state step k - 1 reached is refused: the plant FMU refuses that step */
            if (r->status == OG5_PLANT && k > 0)
                r->k_done = k - 1;
            return;
        }
        if (og5_plant_advance(r, &in, Q, dQ, k, refs, F, ddq, row))
            return;
        r->k_done = k + 1;
    }
}

static void og5_batch_one(og5_batch_run *r)
{
    double Q[5];
    const double t0 = og5_now();
    if (r->coupling == OG5_COUPLING_PLANT) {
        og5_plant_one(r);
        r->wall = og5_now() - t0;
        return;
    }
    og5_batch_begin(r);
    for (long long k = 0; k < r->n; ++k)
        if (og5_efforts(r, 0, Q) ||
            og5_batch_step(r, k, r->refs + 15 * k, Q, r->out + OG5_NCOL * k))
            break;
    r->wall = og5_now() - t0;
}

void og5_batch_runs(size_t m, og5_batch_run *runs)
{
    for (size_t j = 0; j < m; ++j)
        og5_batch_one(runs + j);
}
#endif
