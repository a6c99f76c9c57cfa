/* granlab/bed: see compute_granlab_bed.h for what and why. Every per-particle expression below is
   the atom-style formula it replaces (quoted), evaluated in the same order: LAMMPS's parser
   multiplies left to right, its '^' is pow(), its comparisons give 1.0 or 0.0. */

#include "compute_granlab_bed.h"

#include "atom.h"
#include "error.h"
#include "fix.h"
#include "input.h"
#include "modify.h"
#include "update.h"
#include "utils.h"
#include "variable.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;

namespace {
constexpr double BIG = 1.0e20;    // compute reduce's start of a maximum
// "4.0/3.0*PI*radius^3": the parser folds the constants first; PI is LAMMPS's MathConst::MY_PI
// (math_const.h, not among the wheel's headers)
constexpr double SPHERE = 4.0 / 3.0 * 3.14159265358979323846;
inline double flag(bool b) { return b ? 1.0 : 0.0; }
inline double larger(double one, double two) { return one > two ? one : two; }    // LAMMPS's MAX
}    // namespace

ComputeGranlabBed::ComputeGranlabBed(LAMMPS *lmp, int narg, char **arg) :
    Compute(lmp, narg, arg), below_mode(false), zcap(0.0), wall_radius(0.0), surface_radius(0.0), band(0.0),
    passes(0), values(nullptr)
{
  const char *usage = "compute granlab/bed: expected 'monitors zcap Z wall RC surface RS band B passes P "
                      "contacts FIX prev FIX' or 'below VAR'";
  if (narg < 5) error->all(FLERR, usage);
  scalar_flag = 1;
  extscalar = 0;
  if (strcmp(arg[3], "below") == 0) {
    if (narg != 5) error->all(FLERR, usage);
    below_mode = true;
    zref_var = arg[4];
    return;
  }
  if (strcmp(arg[3], "monitors") != 0 || narg != 18) error->all(FLERR, usage);
  const char *keys[] = {"zcap", "wall", "surface", "band", "passes", "contacts", "prev"};
  for (int k = 0; k < 7; k++)
    if (strcmp(arg[4 + 2 * k], keys[k]) != 0)
      error->all(FLERR, "compute granlab/bed monitors: argument {} must be '{}'", 4 + 2 * k, keys[k]);
  zcap = utils::numeric(FLERR, arg[5], false, lmp);
  wall_radius = utils::numeric(FLERR, arg[7], false, lmp);
  surface_radius = utils::numeric(FLERR, arg[9], false, lmp);
  band = utils::numeric(FLERR, arg[11], false, lmp);
  passes = utils::inumeric(FLERR, arg[13], false, lmp);
  contacts_fix = arg[15];
  prev_fix = arg[17];
  if (passes < 1) error->all(FLERR, "compute granlab/bed: passes must be at least 1");
  if (!atom->radius_flag || !atom->rmass_flag)
    error->all(FLERR, "compute granlab/bed needs atom style sphere (radius and per-atom mass)");
  vector_flag = 1;
  size_vector = NFIXED + passes;
  extvector = 0;
  values = new double[size_vector];
  vector = values;
}

ComputeGranlabBed::~ComputeGranlabBed()
{
  delete[] values;
}

void ComputeGranlabBed::init()
{
  if (below_mode) {
    const int ivar = input->variable->find(zref_var.c_str());
    if (ivar < 0) error->all(FLERR, "compute granlab/bed below: no variable '{}'", zref_var);
    if (!input->variable->equalstyle(ivar))
      error->all(FLERR, "compute granlab/bed below: variable '{}' is not equal-style", zref_var);
    return;
  }
  fix_named(contacts_fix, false);
  fix_named(prev_fix, true);
}

// the fixes are looked up at each use: 'fix ID ...' given again replaces the instance
Fix *ComputeGranlabBed::fix_named(const std::string &id, bool array) const
{
  Fix *fix = modify->get_fix_by_id(id);
  if (!fix || !fix->peratom_flag || (array ? fix->size_peratom_cols < 2 : fix->size_peratom_cols != 0))
    error->all(FLERR, "compute granlab/bed: fix '{}' must exist with a per-atom {}", id,
               array ? "array of z and vz (store/state 0 z vz)" : "vector");
  return fix;
}

double ComputeGranlabBed::reduced_sum(double local) const
{
  double all = 0.0;
  MPI_Allreduce(&local, &all, 1, MPI_DOUBLE, MPI_SUM, world);
  return all;
}

double ComputeGranlabBed::reduced_max(double local) const
{
  double all = 0.0;
  MPI_Allreduce(&local, &all, 1, MPI_DOUBLE, MPI_MAX, world);
  return all;
}

double ComputeGranlabBed::compute_scalar()
{
  invoked_scalar = update->ntimestep;
  if (below_mode) return scalar = volume_below();
  // the surface is the last pass of the vector: computed once for both in one evaluation
  if (!(invoked_flag & Compute::INVOKED_VECTOR)) {
    compute_vector();
    invoked_flag |= Compute::INVOKED_VECTOR;
  }
  return scalar = values[NFIXED + passes - 1];
}

void ComputeGranlabBed::compute_vector()
{
  invoked_vector = update->ntimestep;
  if (below_mode) error->all(FLERR, "compute granlab/bed below has no vector");
  monitors();
}

void ComputeGranlabBed::monitors()
{
  double **x = atom->x, **v = atom->v;
  const double *radius = atom->radius, *rmass = atom->rmass;
  const int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  const double *touching = fix_named(contacts_fix, false)->vector_atom;
  double **prev = fix_named(prev_fix, true)->array_atom;
  cap.assign(nlocal, 0.0);
  resting.assign(nlocal, 0.0);
  double one[NFIXED] = {0.0};
  one[ZMAX] = one[SURFACE_REST] = -BIG;
  for (int i = 0; i < nlocal; i++) {
    if (!(mask[i] & groupbit)) continue;
    const double z = x[i][2], r = radius[i];
    const double inbed = flag(z < zcap);                                   // "z < v_zcap"
    const double rho = sqrt(x[i][0] * x[i][0] + x[i][1] * x[i][1]);      // "sqrt(x*x+y*y)"
    // "(contacts+(sqrt(x*x+y*y)+radius>=RC)+(z<=radius))>0"
    const double rest = flag(touching[i] + flag(rho + r >= wall_radius) + flag(z <= r) > 0.0);
    const double vol = SPHERE * pow(r, 3.0);                               // "4.0/3.0*PI*radius^3"
    // "(sqrt(x*x+y*y)>RS)*(sqrt(x*x+y*y)-RS)"
    const double rim = flag(rho > surface_radius) * (rho - surface_radius);
    const double under = flag(rim < r);
    // "(z+sqrt(radius^2-v_rim^2*(v_rim<radius)))*v_inbed*(v_rim<radius)"
    cap[i] = (z + sqrt(pow(r, 2.0) - pow(rim, 2.0) * under)) * inbed * under;
    resting[i] = rest;
    one[NBED] += inbed;
    one[SUMZ] += z * inbed;                                                // "z*v_inbed"
    one[SUMVZ] += v[i][2] * inbed;                                         // "vz*v_inbed"
    one[ZMAX] = larger(one[ZMAX], z);
    one[NREST] += rest;
    one[VOLFLYING] += vol * (1.0 - rest);                                  // "v_vol*(1-v_resting)"
    one[VOLALL] += vol;
    one[SUMDZREST] += (z - prev[i][0]) * inbed * rest;                     // "(z-f_settle_prev[1])*v_inbed*v_resting"
    one[SUMDVZREST] += (v[i][2] - prev[i][1]) * inbed * rest;
    one[SUMMZ] += rmass[i] * z;                                            // "mass*z"
    one[SURFACE_REST] = larger(one[SURFACE_REST], cap[i] * rest);          // "...*v_resting"
  }
  for (int k = 0; k < NFIXED; k++)
    values[k] = (k == ZMAX || k == SURFACE_REST) ? reduced_max(one[k]) : reduced_sum(one[k]);
  // each pass also counts the particles lower than the band above the surface found so far:
  // "...*((v_resting+((z-radius)<(below+B)))>0)"
  double below = values[SURFACE_REST];
  for (int k = 0; k < passes; k++) {
    double top = -BIG;
    for (int i = 0; i < nlocal; i++) {
      if (!(mask[i] & groupbit)) continue;
      const double near = flag(x[i][2] - radius[i] < below + band);
      top = larger(top, cap[i] * flag(resting[i] + near > 0.0));
    }
    below = values[NFIXED + k] = reduced_max(top);
  }
}

// "v_vol*(z<v_zref)" summed
double ComputeGranlabBed::volume_below()
{
  const int ivar = input->variable->find(zref_var.c_str());
  if (ivar < 0) error->all(FLERR, "compute granlab/bed below: no variable '{}'", zref_var);
  const double zref = input->variable->compute_equal(ivar);
  double **x = atom->x;
  const double *radius = atom->radius;
  const int *mask = atom->mask;
  double one = 0.0;
  for (int i = 0; i < atom->nlocal; i++)
    if (mask[i] & groupbit) one += SPHERE * pow(radius[i], 3.0) * flag(x[i][2] < zref);
  return reduced_sum(one);
}
