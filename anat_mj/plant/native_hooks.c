/* MuJoCo's mjcb_sensor / mjcb_act_gain / mjcb_act_bias for anat-mj plants, in C.

   The arithmetic of anat_mj/plant/encoders.py (Encoders.apply) and
   anat_mj/faults/sensor.py (SensorFault._bias ... _delay), in the same order, so a
   reading is bit-identical to the Python callbacks'. Everything that draws a random
   number or evaluates a profile beta(t) stays in Python: the plant prepares it before
   each physics step (anat_mj/plant/native.py) and these hooks only read it. The
   actuator hooks return the gain and bias Python computed for the step's time and
   command. Built with -ffp-contract=off: no fused multiply-add, as in numpy. The model
   and data pointers a World holds come from anat_mj.native.compiled.mujoco_pointers.

   A call for a model that is not registered (a controller's nominal model) is
   ignored (sensor) or answered 0 (gain, bias), as the Python dispatchers do when no
   callback was installed before; a call with another MjData of a registered model
   (a scratch copy) gets the raw encoders and the healthy motor. */
#include <math.h>
#include <stddef.h>
#include <mujoco/mujoco.h>

enum { BIAS = 0, SCALE, STUCK, CONSTANT, NOISE, GARBAGE, DELAY };
/* Columns of a world's sensor-fault table (one row of FAULT_COLS doubles per fault). */
enum { F_KIND = 0, F_INDEX, F_M, F_BETA, F_DRAW, F_STARTED, F_HOLD, F_HAS_HOLD, F_LAG, F_K0,
       FAULT_COLS };
/* Entries of a world's int64 control array. */
enum { C_ROW = 0, C_K, C_HAS_NOISE, C_HAS_WALK, C_QUANT_ANY, C_QUANT_ALL, CONTROL_LEN };

/* The World: one plant's model, data and the arrays its hooks read. Declared once, here:
   the struct and the layout table that anat_mj/plant/native.py's ctypes mirror is checked
   against (tests/test_native_hooks.py) both come from this list. */
#define WORLD_FIELDS(X)                                                                    \
  X(const mjModel*, m)                                                                     \
  X(const mjData*, d)                                                                      \
  X(int, n)                                                                                \
  X(int, adr)                                                                              \
  X(int, nfault)                                                                           \
  X(const long long*, control)    /* CONTROL_LEN entries */                                \
  X(const double*, noise)         /* (rows, n) white-noise block; the row is control[C_ROW] */ \
  X(const double*, walk)          /* (n,) bias walk */                                     \
  X(const double*, res)           /* (n,) quantization step (1 where off) */               \
  X(const unsigned char*, mask)   /* (n,) quantized channels */                            \
  X(double*, faults)              /* (nfault, FAULT_COLS) */                               \
  X(double* const*, rings)        /* one delay ring per fault (NULL if none) */            \
  X(const long long*, ring_size)  /* (nfault,) */                                          \
  X(const double*, gain)          /* (nu,) gain of each actuator for this step */          \
  X(const double*, bias)          /* (nu,) bias of each actuator for this step [N or N·m] */

typedef struct {
#define DECLARE(type, name) type name;
  WORLD_FIELDS(DECLARE)
#undef DECLARE
} World;

/* The layouts the Python side mirrors, read through plain functions (no struct to mirror):
   the World's fields in declaration order (name, offset, size) and the enums' values by
   name. */
#define FIELD_NAME(type, name) #name,
#define FIELD_OFFSET(type, name) (long long)offsetof(World, name),
#define FIELD_SIZE(type, name) (long long)sizeof(type),
static const char* const field_names[] = {WORLD_FIELDS(FIELD_NAME)};
static const long long field_offsets[] = {WORLD_FIELDS(FIELD_OFFSET)};
static const long long field_sizes[] = {WORLD_FIELDS(FIELD_SIZE)};
#define NFIELDS (int)(sizeof field_names / sizeof field_names[0])

#define CONSTANTS(X)                                                                       \
  X(BIAS) X(SCALE) X(STUCK) X(CONSTANT) X(NOISE) X(GARBAGE) X(DELAY)                      \
  X(F_KIND) X(F_INDEX) X(F_M) X(F_BETA) X(F_DRAW) X(F_STARTED) X(F_HOLD) X(F_HAS_HOLD)     \
  X(F_LAG) X(F_K0) X(FAULT_COLS)                                                           \
  X(C_ROW) X(C_K) X(C_HAS_NOISE) X(C_HAS_WALK) X(C_QUANT_ANY) X(C_QUANT_ALL) X(CONTROL_LEN)
#define CONSTANT_NAME(name) #name,
#define CONSTANT_VALUE(name) (long long)(name),
static const char* const constant_names[] = {CONSTANTS(CONSTANT_NAME)};
static const long long constant_values[] = {CONSTANTS(CONSTANT_VALUE)};
#define NCONSTANTS (int)(sizeof constant_names / sizeof constant_names[0])

int anat_world_size(void) { return (int)sizeof(World); }
int anat_field_count(void) { return NFIELDS; }
const char* anat_field_name(int i) { return i >= 0 && i < NFIELDS ? field_names[i] : NULL; }
long long anat_field_offset(int i) { return i >= 0 && i < NFIELDS ? field_offsets[i] : -1; }
long long anat_field_size(int i) { return i >= 0 && i < NFIELDS ? field_sizes[i] : -1; }
int anat_constant_count(void) { return NCONSTANTS; }
const char* anat_constant_name(int i) {
  return i >= 0 && i < NCONSTANTS ? constant_names[i] : NULL;
}
long long anat_constant_value(int i) { return i >= 0 && i < NCONSTANTS ? constant_values[i] : -1; }

#define MAX_WORLDS 4096
static World worlds[MAX_WORLDS];
static int nworlds = 0;

int anat_register(const World* w) {
  if (nworlds >= MAX_WORLDS) return -1;
  worlds[nworlds] = *w;
  return nworlds++;
}

void anat_unregister(const mjModel* m) {
  for (int i = 0; i < nworlds; i++) {
    if (worlds[i].m == m) {
      worlds[i] = worlds[--nworlds];
      return;
    }
  }
}

int anat_world_count(void) { return nworlds; }

static const World* find(const mjModel* m) {
  for (int i = 0; i < nworlds; i++)
    if (worlds[i].m == m) return &worlds[i];
  return NULL;
}

static void blend(double* y, double beta, double value) {
  if (beta == 1.0)
    *y = value;
  else if (beta != 0.0)
    *y = (1.0 - beta) * *y + beta * value;
}

static void encoder(const World* w, double* y) {
  const long long* c = w->control;
  int n = w->n;
  if (c[C_HAS_NOISE]) {
    const double* row = w->noise + c[C_ROW] * n;
    for (int i = 0; i < n; i++) y[i] += row[i];
  }
  if (c[C_HAS_WALK])
    for (int i = 0; i < n; i++) y[i] += w->walk[i];
  if (c[C_QUANT_ANY]) {
    for (int i = 0; i < n; i++) {
      double q = rint(y[i] / w->res[i]) * w->res[i];
      if (c[C_QUANT_ALL] || w->mask[i]) y[i] = q;
    }
  }
}

static void sensor_fault(const World* w, int j, double* y) {
  double* f = w->faults + (size_t)j * FAULT_COLS;
  double* yi = y + (int)f[F_INDEX];
  double beta = f[F_BETA];
  switch ((int)f[F_KIND]) {
    case BIAS:
      if (beta != 0.0) *yi += f[F_M] * beta;
      break;
    case SCALE:
      if (beta != 0.0) *yi *= 1.0 + f[F_M] * beta;
      break;
    case STUCK:
      if (f[F_HAS_HOLD] == 0.0 && f[F_STARTED] != 0.0) {
        f[F_HOLD] = *yi;
        f[F_HAS_HOLD] = 1.0;
      }
      if (f[F_HAS_HOLD] != 0.0) blend(yi, beta, f[F_HOLD]);
      break;
    case CONSTANT:
      blend(yi, beta, f[F_M]);
      break;
    case NOISE:
      if (beta != 0.0) *yi += f[F_M] * beta * f[F_DRAW];
      break;
    case GARBAGE:
      if (beta != 0.0) blend(yi, beta, f[F_DRAW]);
      break;
    case DELAY: {
      double* ring = w->rings[j];
      long long size = w->ring_size[j], k = w->control[C_K];
      ring[k % size] = *yi;
      if (beta != 0.0) {
        long long back = k - (long long)f[F_LAG], k0 = (long long)f[F_K0];
        *yi = ring[(back > k0 ? back : k0) % size];
      }
      break;
    }
  }
}

void anat_sensor(const mjModel* m, mjData* d, int stage) {
  if (stage != mjSTAGE_POS) return;
  const World* w = find(m);
  if (w == NULL || w->d != d) return;
  double* y = d->sensordata + w->adr;
  encoder(w, y);
  for (int j = 0; j < w->nfault; j++) sensor_fault(w, j, y);
}

mjtNum anat_gain(const mjModel* m, const mjData* d, int id) {
  const World* w = find(m);
  if (w == NULL) return 0.0;
  return w->d == d ? w->gain[id] : m->actuator_gainprm[id * mjNGAIN];
}

mjtNum anat_bias(const mjModel* m, const mjData* d, int id) {
  const World* w = find(m);
  if (w == NULL || w->d != d) return 0.0;
  return w->bias[id];
}
