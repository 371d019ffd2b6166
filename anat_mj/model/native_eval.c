/* The nominal-model evaluations of W worlds in one call (anat_mj/model/evaluate.py).
   Each function is, world by world, the chain of MuJoCo calls and the arithmetic of its
   Python original in evaluate.py, in the same order, so the results are bit-identical.
   Every array argument is a C-contiguous (W, n) stack (M: (W, n, n)); world w reads and
   writes its row. A world whose flag in `active` is 0 is skipped. Built with
   -ffp-contract=off, so a·b + c rounds twice, as numpy does. */
#include <mujoco/mujoco.h>

/* One world: its nominal MjModel and the evaluator's own scratch MjData. */
typedef struct {
  const mjModel* m;
  mjData* d;
} World;

/* One call: the worlds and the arrays it reads and writes, in the function's order
   (one argument, so that a call from Python costs one conversion). */
typedef struct {
  int count;
  int n;
  const World* worlds;
  const unsigned char* active;
  double* a[6];
} Call;

int anat_eval_world_size(void) { return (int)sizeof(World); }
int anat_eval_call_size(void) { return (int)sizeof(Call); }

static void set_state(const World* w, int n, const double* q, const double* qd) {
  for (int i = 0; i < n; i++) w->d->qpos[i] = q[i];
  for (int i = 0; i < n; i++) w->d->qvel[i] = qd[i];
  mj_kinematics(w->m, w->d);
  mj_comPos(w->m, w->d);
}

/* h = C q̇ + G + D q̇ (rne minus qfrc_passive), with the kinematics already done. */
static void bias(const World* w, int n, double* h) {
  mj_comVel(w->m, w->d);
  mj_rne(w->m, w->d, 0, h);
  mj_passive(w->m, w->d);
  for (int i = 0; i < n; i++) h[i] -= w->d->qfrc_passive[i];
}

/* acc = M(q)⁻¹ (τ − C q̇ − G − D q̇); M stays factorised for anat_mul_m. */
/* a: q, qd, tau, acc, h (scratch), rhs (scratch). */
void anat_accelerations(const Call* c) {
  int n = c->n;
  const double *q = c->a[0], *qd = c->a[1], *tau = c->a[2];
  double *acc = c->a[3], *h = c->a[4], *rhs = c->a[5];
  for (int w = 0; w < c->count; w++) {
    if (!c->active[w]) continue;
    const World* e = &c->worlds[w];
    int r = w * n;
    set_state(e, n, q + r, qd + r);
    mj_crb(e->m, e->d);
    mj_factorM(e->m, e->d);
    mj_comVel(e->m, e->d);
    mj_rne(e->m, e->d, 0, h + r);
    mj_passive(e->m, e->d);
    for (int i = 0; i < n; i++) rhs[r + i] = tau[r + i] - h[r + i];
    for (int i = 0; i < n; i++) rhs[r + i] += e->d->qfrc_passive[i];
    mj_solveM(e->m, e->d, acc + r, rhs + r, 1);
  }
}

/* out = M z at the configuration of the last anat_accelerations. */
/* a: z, out. */
void anat_mul_m(const Call* c) {
  int n = c->n;
  const double* z = c->a[0];
  double* out = c->a[1];
  for (int w = 0; w < c->count; w++) {
    if (!c->active[w]) continue;
    mj_mulM(c->worlds[w].m, c->worlds[w].d, out + w * n, z + w * n);
  }
}

/* M(q) and h = C q̇ + G + D q̇ at (q, q̇). */
/* a: q, qd, M, h. */
void anat_dynamics(const Call* c) {
  int n = c->n;
  const double *q = c->a[0], *qd = c->a[1];
  double *M = c->a[2], *h = c->a[3];
  for (int w = 0; w < c->count; w++) {
    if (!c->active[w]) continue;
    const World* e = &c->worlds[w];
    set_state(e, n, q + w * n, qd + w * n);
    mj_crb(e->m, e->d);
    mj_fullM(e->m, e->d, M + w * n * n);
    bias(e, n, h + w * n);
  }
}

/* h = C q̇ + G + D q̇ at (q, q̇). */
/* a: q, qd, h. */
void anat_bias(const Call* c) {
  int n = c->n;
  const double *q = c->a[0], *qd = c->a[1];
  double* h = c->a[2];
  for (int w = 0; w < c->count; w++) {
    if (!c->active[w]) continue;
    set_state(&c->worlds[w], n, q + w * n, qd + w * n);
    bias(&c->worlds[w], n, h + w * n);
  }
}
