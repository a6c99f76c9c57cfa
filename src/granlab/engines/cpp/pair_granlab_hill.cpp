/* granlab/hill: see pair_granlab_hill.h. Per contact (DESIGN 2, memo eqs. 1-15):
   delta = Ri + Rj - r; kn = 4/3 sqrt(Reff) Eeff, kt = 8 sqrt(Reff) Geff,
   gn = alpha sqrt(meff kn), gt = alpha sqrt(meff kt);
   Fn = kn delta^3/2 + gn delta^1/4 delta' - Fm (Fm: moisture, eq. 10);
   Ft from the effective tangential overlap xi (eq. 11-12), Coulomb limit
   mu Fn on the net Fn, 0 in tension. Contact point at the middle of the
   overlap (memo eq. 1): lever arms R - delta/2. */

#include "pair_granlab_hill.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "fix_granlab_hill_history.h"
#include "granlab_contact_batch.h"
#include "granlab_tangential.h"
#include "force.h"
#include "memory.h"
#include "modify.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "update.h"
#include "utils.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <immintrin.h>

using namespace LAMMPS_NS;

static const char *const FORMS[] = {"none", "exponential", "suction", "bridge"};

// exp(-u) for 0 <= u < 1/2, the suction's decay over a pair's reach (gap 2s < R0, report 7.1):
// exp(-k/64) from a table times the degree-6 Taylor polynomial of exp(-d), d < 1/64 (its error
// d^7/7! < 1e-16); libm's exp took about 8 % of a moist run on the paper bed
static constexpr int DECAY_PER_UNIT = 64, DECAY_LAST = 32;    // steps of 1/64 up to u = 1/2
static const std::array<double, DECAY_LAST + 1> DECAY_STEPS = [] {
  std::array<double, DECAY_LAST + 1> t{};
  for (int k = 0; k <= DECAY_LAST; k++) t[k] = exp(-k / double(DECAY_PER_UNIT));
  return t;
}();
// exp(-d) = sum (-d)^n / n!, evaluated as c0 - d (c1 - d (c2 - ...))
static constexpr double DECAY_TAYLOR[] = {1.0, 1.0, 1.0 / 2, 1.0 / 6, 1.0 / 24, 1.0 / 120, 1.0 / 720};
static constexpr int DECAY_DEGREE = 6;

static inline double suction_decay(double u)
{
  const int k = std::min(std::max(static_cast<int>(u * DECAY_PER_UNIT), 0), DECAY_LAST);
  const double d = u - k / double(DECAY_PER_UNIT);
  double p = DECAY_TAYLOR[DECAY_DEGREE];
  for (int n = DECAY_DEGREE - 1; n >= 0; n--) p = DECAY_TAYLOR[n] - d * p;
  return DECAY_STEPS[k] * p;
}

PairGranlabHill::PairGranlabHill(LAMMPS *lmp) :
    Pair(lmp), moisture(NONE), coulomb_absolute(0), bridge_on_contact(false), fmax(0.0), rm(0.0), scr(0.0), tau(0.0), volume(0.0), theta(0.0),
    gamma(0.0), e_eff(nullptr), g_eff(nullptr), alpha(nullptr), mu(nullptr), shear_ratio(nullptr), maxrad(0.0), history(nullptr), batch(new granlab::ContactBatch), simd(false), simd_contacts(false)
{
  single_enable = 1;
  restartinfo = 0;    // every granlab deck redefines its pair style
  no_virial_fdotr_compute = 1;
  finitecutflag = 1;
  beyond_contact = 1;
}

PairGranlabHill::~PairGranlabHill()
{
  delete batch;
  if (allocated) {
    memory->destroy(setflag);
    memory->destroy(cutsq);
    memory->destroy(e_eff);
    memory->destroy(g_eff);
    memory->destroy(alpha);
    memory->destroy(mu);
    memory->destroy(shear_ratio);
  }
}

void PairGranlabHill::allocate()
{
  allocated = 1;
  const int n = atom->ntypes + 1;
  memory->create(setflag, n, n, "pair:setflag");
  memory->create(cutsq, n, n, "pair:cutsq");
  memory->create(e_eff, n, n, "pair:e_eff");
  memory->create(g_eff, n, n, "pair:g_eff");
  memory->create(alpha, n, n, "pair:alpha");
  memory->create(mu, n, n, "pair:mu");
  memory->create(shear_ratio, n, n, "pair:shear_ratio");
  for (int i = 0; i < n; i++)
    for (int j = 0; j < n; j++) setflag[i][j] = 0;
}

void PairGranlabHill::settings(int narg, char **arg)
{
  moisture = NONE;
  coulomb_absolute = 0;
  bridge_on_contact = false;
  tangential = granlab::MEMO;
  arm_shift = 0.5;
  auto num = [&](int k) { return utils::numeric(FLERR, arg[k], false, lmp); };
  int iarg = 0;
  while (iarg < narg) {
    const std::string key = arg[iarg];
    if (key == "coulomb" && iarg + 1 < narg) {
      const std::string how = arg[iarg + 1];
      if (how != "signed" && how != "absolute" && how != "elastic")
        error->all(FLERR, "pair granlab/hill: coulomb must be 'signed' (memo eq. 11), 'absolute' or 'elastic'");
      coulomb_absolute = how == "absolute" ? 1 : (how == "elastic" ? 2 : 0);
      iarg += 2;
      continue;
    }
    if (key == "tangential" && iarg + 1 < narg) {
      tangential = granlab::tangential_rule(arg[iarg + 1]);
      if (tangential < 0)
        error->all(FLERR, "pair granlab/hill: tangential must be 'memo' (report Appendix D eqs. 11-12), "
                   "'incremental' (LAMMPS mindlin's order) or 'demp' (report 9.5.1)");
      iarg += 2;
      continue;
    }
    if (key == "geometry" && iarg + 1 < narg) {
      const std::string how = arg[iarg + 1];
      if (how != "memo" && how != "lammps")
        error->all(FLERR, "pair granlab/hill: geometry must be 'memo' (contact point mid-way in the overlap, "
                   "overlap turned with the spin; memo eqs. 1-2) or 'lammps' (pair granular's, for comparisons)");
      arm_shift = how == "memo" ? 0.5 : 0.0;
      iarg += 2;
      continue;
    }
    if (key == "bridges" && iarg + 1 < narg) {
      const std::string when = arg[iarg + 1];
      if (when != "reach" && when != "contact")
        error->all(FLERR, "pair granlab/hill: bridges must be 'reach' (every pair within the moisture reach, "
                   "DEMP-3D) or 'contact' (a pair once it has touched, until rupture: PFC3D)");
      bridge_on_contact = when == "contact";
      iarg += 2;
      continue;
    }
    if (key != "moisture" || iarg + 1 >= narg)
      error->all(FLERR, "pair granlab/hill: expected 'moisture none | exponential Fmax Rm Scr | suction tau | "
                 "bridge V theta gamma', 'bridges reach | contact', 'coulomb signed | absolute | elastic' and/or "
                 "'tangential memo | incremental | demp'");
    const std::string form = arg[iarg + 1];
    const int left = narg - iarg - 2;
    if (form == "none") {
      moisture = NONE;
      iarg += 2;
    } else if (form == "exponential" && left >= 3) {
      moisture = EXPONENTIAL;
      fmax = num(iarg + 2), rm = num(iarg + 3), scr = num(iarg + 4);
      if (fmax < 0.0 || rm <= 0.0 || scr < 0.0)
        error->all(FLERR, "pair granlab/hill: exponential moisture needs Fmax >= 0, Rm > 0, Scr >= 0");
      iarg += 5;
    } else if (form == "suction" && left >= 1) {
      moisture = SUCTION;
      tau = num(iarg + 2);
      if (tau < 0.0) error->all(FLERR, "pair granlab/hill: suction tau must be >= 0 (Pa)");
      iarg += 3;
    } else if (form == "bridge" && left >= 3) {
      moisture = BRIDGE;
      volume = num(iarg + 2), theta = num(iarg + 3), gamma = num(iarg + 4);
      if (volume <= 0.0 || theta < 0.0 || theta >= 0.5 * M_PI || gamma < 0.0)
        error->all(FLERR, "pair granlab/hill: bridge needs V > 0 (m3), 0 <= theta < pi/2 (rad), gamma >= 0 (N/m)");
      iarg += 5;
    } else {
      error->all(FLERR, "pair granlab/hill: unknown or incomplete moisture form '{}'", form);
    }
  }
}

void PairGranlabHill::coeff(int narg, char **arg)
{
  if (narg != 6) error->all(FLERR, "pair_coeff granlab/hill: expected I J E_eff G_eff alpha mu");
  if (!allocated) allocate();
  int ilo, ihi, jlo, jhi;
  utils::bounds(FLERR, arg[0], 1, atom->ntypes, ilo, ihi, error);
  utils::bounds(FLERR, arg[1], 1, atom->ntypes, jlo, jhi, error);
  const double e = utils::numeric(FLERR, arg[2], false, lmp);
  const double g = utils::numeric(FLERR, arg[3], false, lmp);
  const double a = utils::numeric(FLERR, arg[4], false, lmp);
  const double m = utils::numeric(FLERR, arg[5], false, lmp);
  if (e <= 0.0 || g <= 0.0 || a < 0.0 || m < 0.0)
    error->all(FLERR, "pair_coeff granlab/hill: needs E_eff > 0, G_eff > 0, alpha >= 0, mu >= 0");
  for (int i = ilo; i <= ihi; i++)
    for (int j = MAX(jlo, i); j <= jhi; j++) {
      e_eff[i][j] = e, g_eff[i][j] = g, alpha[i][j] = a, mu[i][j] = m;
      setflag[i][j] = 1;
    }
}

void PairGranlabHill::init_style()
{
  if (!atom->radius_flag || !atom->rmass_flag || !atom->omega_flag || !atom->torque_flag)
    error->all(FLERR, "pair granlab/hill needs atom_style sphere");
  if (comm->ghost_velocity == 0) error->all(FLERR, "pair granlab/hill needs 'comm_modify vel yes'");
  if (force->newton_pair) error->all(FLERR, "pair granlab/hill needs 'newton off'");
  // largest radius per atom type (granlab: one type per size class) and overall
  const int ntypes = atom->ntypes;
  std::vector<double> mine(ntypes + 1, 0.0);
  for (int i = 0; i < atom->nlocal; i++) mine[atom->type[i]] = MAX(mine[atom->type[i]], atom->radius[i]);
  typerad.assign(ntypes + 1, 0.0);
  MPI_Allreduce(mine.data(), typerad.data(), ntypes + 1, MPI_DOUBLE, MPI_MAX, world);
  maxrad = *std::max_element(typerad.begin(), typerad.end());

  // the moisture term acts up to its reach beyond contact. Several types: a type-based list
  // whose cut-off per pair of types is their largest touching distance plus their reach (a
  // pair of small particles does not carry the reach of the largest). One type: a size-based
  // list, the reach in the skin, rebuilds that keep it covered (see the history fix).
  size_list = ntypes == 1;
  // the suction of pairs apart four at a time where the processor has AVX2 and FMA
  // (GRANLAB_SCALAR=1 in the environment: the scalar loop, for comparisons)
  const char *scalar = getenv("GRANLAB_SCALAR");
  simd = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma") && !(scalar && std::string(scalar) == "1");
  simd_contacts = __builtin_cpu_supports("avx2") && !(scalar && std::string(scalar) == "1");
  const double reach = moisture_reach(maxrad, maxrad);
  if (size_list) {
    neighbor->add_request(this, NeighConst::REQ_SIZE);
    if (reach > 0.0 && !bridge_on_contact && neighbor->skin <= reach)
      error->all(FLERR, "pair granlab/hill: neighbor skin {:.6g} m must exceed the moisture reach {:.6g} m "
                 "(granlab adds it to the skin for a bed of one atom type)", neighbor->skin, reach);
  } else {
    neighbor->add_request(this);
  }

  history = dynamic_cast<FixGranlabHillHistory *>(modify->get_fix_by_id("GRANLAB_HILL_HISTORY"));
  if (!history)
    history = dynamic_cast<FixGranlabHillHistory *>(
        modify->add_fix("GRANLAB_HILL_HISTORY all granlab/hill/history"));
  if (!history) error->all(FLERR, "pair granlab/hill: cannot create its history fix");
  history->set_owner(this);
  history->set_trigger(size_list && reach > 0.0 && !bridge_on_contact ? 0.5 * (neighbor->skin - reach) : 0.0);
  // rebuilds once a particle has moved half of this (LAMMPS's skin / 2, or the trigger above):
  // a pair apart by more than touching + contact_skin at a build does not touch before the next
  contact_skin = size_list && reach > 0.0 && !bridge_on_contact ? neighbor->skin - reach : neighbor->skin;
  // 'bridges contact': the list is the dry one and bridged pairs beyond it are held; their
  // partners must be ghosts up to the reach
  history->hold_unlisted(bridge_on_contact && reach > 0.0);
  if (bridge_on_contact && reach > 0.0 && atom->map_style == Atom::MAP_NONE)
    error->all(FLERR, "pair granlab/hill: 'bridges contact' needs 'atom_modify map array' (held bridges "
               "find their partner by its ID)");
  if (bridge_on_contact && reach > 0.0 && comm->mode != Comm::SINGLE)
    error->all(FLERR, "pair granlab/hill: 'bridges contact' needs 'comm_modify mode single' (held bridges "
               "need ghosts out to the moisture reach, beyond the per-type ghost cut-offs of mode multi)");
  if (bridge_on_contact && reach > 0.0)
    comm->cutghostuser = MAX(comm->cutghostuser, 2.0 * maxrad + reach + neighbor->skin);

  if (comm->me == 0) {
    std::string form;
    if (moisture == EXPONENTIAL) form = fmt::format(" Fmax {} N, Rm {} m, Scr {} m", fmax, rm, scr);
    if (moisture == SUCTION) form = fmt::format(" tau {} Pa (Fmax = tau pi R0^2, decay R0)", tau);
    if (moisture == BRIDGE) form = fmt::format(" V {} m3, theta {} rad, gamma {} N/m", volume, theta, gamma);
    utils::logmesg(lmp, "granlab/hill: moisture {}{}; {}reach {} m beyond contact, neighbour skin {} m; "
                   "{} neighbour list; Coulomb limit on the {} normal force; tangential rule {}, contact geometry {}; "
                   "contacts {}{}\n",
                   FORMS[moisture], form,
                   moisture == NONE ? "" : (bridge_on_contact ? "bridges formed on contact, held to rupture "
                                                                "(dry list, bridged pairs beyond it held); "
                                                              : "every pair within the reach attracted; "),
                   reach,
                   neighbor->skin, size_list ? "size-based" : "per-type cut-off",
                   coulomb_absolute == 1 ? "absolute" : (coulomb_absolute == 2 ? "elastic (before moisture)" : "signed net"),
                   tangential == granlab::MEMO ? "memo" : (tangential == granlab::DEMP ? "demp" : "incremental"),
                   arm_shift > 0.0 ? "memo (R - delta/2, turned with the spin)" : "lammps (velocity at R, overlap projected)",
                   simd_contacts ? "four at a time (AVX2)" : "two at a time (SSE2)",
                   moisture == SUCTION && !bridge_on_contact ? (simd ? "; suction of pairs apart vectorised (AVX2)"
                                                                     : "; suction of pairs apart scalar") : "");
  }
}

void PairGranlabHill::init_list(int id, NeighList *ptr)
{
  Pair::init_list(id, ptr);
  if (history) history->set_list(ptr);
}

double PairGranlabHill::init_one(int i, int j)
{
  if (setflag[i][j] == 0) error->all(FLERR, "pair granlab/hill: pair_coeff {} {} is missing", i, j);
  e_eff[j][i] = e_eff[i][j], g_eff[j][i] = g_eff[i][j], alpha[j][i] = alpha[i][j], mu[j][i] = mu[i][j];
  shear_ratio[i][j] = shear_ratio[j][i] = sqrt(6.0 * g_eff[i][j] / e_eff[i][j]);
  // the pair of types' coefficients side by side, for the contact batch's gather
  const int stride = atom->ntypes + 1;
  if (static_cast<int>(coeffs.size()) != stride * stride) coeffs.assign(stride * stride, {});
  coeffs[i * stride + j] = coeffs[j * stride + i] = {e_eff[i][j], g_eff[i][j], alpha[i][j], shear_ratio[i][j], mu[i][j]};
  // size-based list: binning and ghost cut-off of the largest touching pair (the reach is in
  // the skin); per-type list: the types' largest touching distance plus their reach
  // ('bridges contact': the dry distance; the history fix holds bridged pairs beyond it)
  if (size_list) return 2.0 * maxrad;
  return typerad[i] + typerad[j] + (bridge_on_contact ? 0.0 : moisture_reach(typerad[i], typerad[j]));
}

double PairGranlabHill::moisture_reach(double ri, double rj) const
{
  switch (moisture) {
    case EXPONENTIAL: return fmax > 0.0 ? 2.0 * scr : 0.0;
    case SUCTION: return tau > 0.0 ? 0.5 * (ri + rj) : 0.0;    // gap 2s < R0 = (Ri + Rj) / 2
    case BRIDGE: return gamma > 0.0 ? (1.0 + 0.5 * theta) * cbrt(volume) : 0.0;    // Lian et al. 1993
    default: return 0.0;
  }
}

// Liquid bridge force at half gap s >= 0 between spheres of (Derjaguin) radius r: toroidal
// meniscus (Lian et al. 1993; report eqs. 9-11) whose volume (the toroid's, in closed form; it
// equals report eq. 12) is V, on the branch with an open neck (r2 >= 0); both roots by bisection.
double PairGranlabHill::bridge_force(double s, double r) const
{
  auto neck = [&](double phi, double &r1) {
    r1 = (s + r * (1.0 - cos(phi))) / cos(phi + theta);
    return r * sin(phi) - r1 * (1.0 - sin(phi + theta));
  };
  auto excess_volume = [&](double phi) {
    double r1;
    const double r2 = neck(phi, r1);
    const double zc = s + r * (1.0 - cos(phi));    // contact line above the mid-plane
    const double a = r1 + r2;
    const double q = sqrt(MAX(0.0, r1 * r1 - zc * zc));
    const double ring = M_PI * ((a * a + r1 * r1) * zc - zc * zc * zc / 3.0 -
                                a * (zc * q + r1 * r1 * asin(MIN(1.0, zc / r1))));
    const double h = r * (1.0 - cos(phi));
    return 2.0 * (ring - M_PI * h * h * (3.0 * r - h) / 3.0) - volume;
  };
  auto bisect = [](auto fn, double lo, double hi) {
    for (int it = 0; it < 64; it++) {
      const double mid = 0.5 * (lo + hi);
      if (fn(mid) < 0.0) lo = mid;
      else hi = mid;
    }
    return 0.5 * (lo + hi);
  };
  double r1;
  double lo = 1e-6, hi = 0.5 * M_PI - theta - 1e-6;
  if (neck(lo, r1) < 0.0) lo = bisect([&](double p) { double t; return neck(p, t); }, lo, hi);
  if (excess_volume(lo) > 0.0) return 0.0;    // even the thinnest bridge holds more than V
  const double r2 = neck(bisect(excess_volume, lo, hi), r1);
  return M_PI * gamma * r2 * (r1 + r2) / r1;    // report eq. 9 (gorge method)
}

inline double PairGranlabHill::moisture_force(double s, double ri, double rj) const
{
  switch (moisture) {
    case EXPONENTIAL:    // memo eq. 10
      if (s < 0.0) return fmax;
      return s < scr ? fmax * exp(-s / rm) : 0.0;
    case SUCTION: {      // report 7.1 / 9.2: Fmax = tau pi R0^2, decay R0, while 2s < R0
      const double r0 = 0.5 * (ri + rj);
      const double f0 = tau * M_PI * r0 * r0;
      if (s < 0.0) return f0;
      return 2.0 * s < r0 ? f0 * suction_decay(s / r0) : 0.0;
    }
    case BRIDGE: {       // Model I; unequal spheres through the Derjaguin radius
      if (2.0 * MAX(s, 0.0) >= (1.0 + 0.5 * theta) * cbrt(volume)) return 0.0;
      return bridge_force(MAX(s, 0.0), 2.0 * ri * rj / (ri + rj));
    }
    default: return 0.0;
  }
}

// a particle against a body: the pair's form with the body as the partner. A face has no radius
// of its own: the suction's R0 = (Ri + Rj) / 2 (report 7.2) takes the particle's radius for both,
// and the bridge's Derjaguin radius 2 Ri Rj / (Ri + Rj) its limit 2 r (a sphere on a plane)
double PairGranlabHill::body_moisture_force(double s, double r, double rbody) const
{
  if (moisture == BRIDGE) {
    if (2.0 * MAX(s, 0.0) >= (1.0 + 0.5 * theta) * cbrt(volume)) return 0.0;
    return bridge_force(MAX(s, 0.0), rbody > 0.0 ? 2.0 * r * rbody / (r + rbody) : 2.0 * r);
  }
  return moisture_force(s, r, r);
}

// each atom's listed pairs sorted, without a square root or a branch: touching (their
// separation kept for the contact law), apart within the moisture reach ('bridges contact': only
// those still bridged), or neither (their touch flag cleared: an opened contact forgets its
// tangential overlap); the contacts of an atom run once its list is sorted
template <bool MOIST> void PairGranlabHill::sort_pairs(bool update_history)
{
  const bool bridges = bridge_on_contact;
  const Place *const at = places.data();
  const Reach reach = reach_rule();
  for (int ii = 0; ii < list->inum; ii++) {
    const int i = list->ilist[ii];
    const double xi = at[i].x, yi = at[i].y, zi = at[i].z, ri = at[i].radius;
    const int *const jlist = list->firstneigh[i];
    const int jnum = list->numneigh[i];
    const int jnear = MOIST ? nnear[i] : jnum;    // a dry list holds only pairs that can touch
    touching.make_room(jnum);
    int *const tjj = touching.jj.data(), *const tj = touching.j.data();
    double *const tdx = touching.dx.data(), *const tdy = touching.dy.data(), *const tdz = touching.dz.data();
    double *const trsq = touching.rsq.data();
    if (MOIST) apart.make_room(jnum);
    int *const ai = apart.i.data(), *const aj = apart.j.data(), *const ajj = apart.jj.data();
    double *const adx = apart.dx.data(), *const ady = apart.dy.data(), *const adz = apart.dz.data();
    double *const arsq = apart.rsq.data(), *const arad = apart.radsum.data();
    char *const touch = &history->touched(i, 0);
    int ntouching = 0, n = apart.n;
    for (int jj = 0; jj < jnear; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      const double dx = xi - at[j].x, dy = yi - at[j].y, dz = zi - at[j].z;
      const double radsum = ri + at[j].radius;
      const double rsq = dx * dx + dy * dy + dz * dz;
      const bool overlapping = rsq < radsum * radsum;
      // the contact gathers j's velocity and spin and the pair's overlap once i's list is
      // sorted: their cache lines are asked for now (v, omega: arrays apart from x)
      if (overlapping) {
        __builtin_prefetch(&motions[j]);
        __builtin_prefetch(history->overlap(i, jj));
      }
      tjj[ntouching] = jj, tj[ntouching] = j, tdx[ntouching] = dx, tdy[ntouching] = dy, tdz[ntouching] = dz, trsq[ntouching] = rsq;
      ntouching += overlapping;
      if (MOIST) {
        const double lim = reach.limit(radsum);
        const bool near = (rsq < lim * lim) & (!bridges | (touch[jj] != 0));
        ai[n] = i, aj[n] = j, ajj[n] = jj, adx[n] = dx, ady[n] = dy, adz[n] = dz, arsq[n] = rsq, arad[n] = radsum;
        n += near & !overlapping;
        if (update_history) touch[jj] = overlapping | (bridges & near) ? touch[jj] : 0;
      } else if (update_history) {
        touch[jj] = overlapping ? touch[jj] : 0;
      }
    }
    // the pairs that cannot touch before the next build: their attraction only (no history)
    for (int jj = jnear; jj < jnum; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      const double dx = xi - at[j].x, dy = yi - at[j].y, dz = zi - at[j].z;
      const double radsum = ri + at[j].radius;
      const double rsq = dx * dx + dy * dy + dz * dz;
      const double lim = reach.limit(radsum);
      ai[n] = i, aj[n] = j, ajj[n] = jj, adx[n] = dx, ady[n] = dy, adz[n] = dz, arsq[n] = rsq, arad[n] = radsum;
      n += rsq < lim * lim;
    }
    apart.n = n;
    for (int k = 0; k < ntouching; k++) {
      if (batch->n == granlab::ContactBatch::SIZE) flush_contacts(update_history);
      add_contact(i, tj[k], tjj[k], tdx[k], tdy[k], tdz[k], trsq[k]);
    }
    if (MOIST && apart.n >= APART_CHUNK) attract_apart(update_history);
  }
  flush_contacts(update_history);
  if (MOIST) attract_apart(update_history);
}

void PairGranlabHill::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);
  const bool update_history = !update->setupflag;
  apart.n = 0;
  pack_atoms();
  // a dry stage has no pairs apart to keep: its loop stores nothing for them
  if (moisture == NONE)
    sort_pairs<false>(update_history);
  else
    sort_pairs<true>(update_history);
  compute_held(update_history);
  if (update_history) history->changed();
}

// a pair's moisture reach beyond contact, as moisture_reach() gives it: suction its own
// R0 = (Ri + Rj) / 2, the other forms one distance
PairGranlabHill::Reach PairGranlabHill::reach_rule() const
{
  return moisture == SUCTION ? Reach{0.5, 0.0} : Reach{0.0, moisture_reach(maxrad, maxrad)};
}

// after each list build (called by the history fix before it aligns the overlaps): a per-type
// cut-off holds the largest radii of both types; the pairs farther apart than their own
// touching distance plus reach plus the skin are dropped, since they cannot come within reach
// before the next build (LAMMPS rebuilds once a particle has moved half the skin). 'bridges
// contact' trims to the dry distance: a bridged pair beyond it is held by the history fix.
//
// Each atom's kept pairs are then split, in their list order: first those within touching plus
// contact_skin (they may touch before the next build), then the others, which can only attract
// (sort_pairs gives them no contact and no history). A dry list is all near.
void PairGranlabHill::trim_list()
{
  if (!list) return;
  if (static_cast<int>(nnear.size()) < atom->nmax) nnear.resize(atom->nmax);
  const double *const *const x = atom->x;
  const double *const radius = atom->radius;
  const bool trim = !size_list;
  const bool split = moisture != NONE;
  const Reach reach = bridge_on_contact ? Reach{0.0, 0.0} : reach_rule();
  const double skin = neighbor->skin;
  for (int ii = 0; ii < list->inum; ii++) {
    const int i = list->ilist[ii];
    int *const jlist = list->firstneigh[i];
    const int jnum = list->numneigh[i];
    if (!split && !trim) {
      nnear[i] = jnum;
      continue;
    }
    far_scratch.clear();
    int kept = 0;
    for (int jj = 0; jj < jnum; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      const double dx = x[i][0] - x[j][0], dy = x[i][1] - x[j][1], dz = x[i][2] - x[j][2];
      const double rsq = dx * dx + dy * dy + dz * dz;
      const double radsum = radius[i] + radius[j];
      const double lim = reach.limit(radsum) + skin, touch_lim = radsum + contact_skin;
      if (trim && rsq >= lim * lim) continue;
      if (split && rsq >= touch_lim * touch_lim) far_scratch.push_back(jlist[jj]);
      else jlist[kept++] = jlist[jj];
    }
    nnear[i] = kept;
    for (const int entry : far_scratch) jlist[kept++] = entry;
    list->numneigh[i] = kept;
  }
}

void PairGranlabHill::TouchingPairs::make_room(int more)
{
  if (static_cast<int>(rsq.size()) >= more) return;
  const size_t size = std::max(static_cast<size_t>(more), 2 * rsq.size());
  jj.resize(size);
  j.resize(size);
  for (auto *v : {&dx, &dy, &dz, &rsq}) v->resize(size);
}

void PairGranlabHill::ApartPairs::make_room(int more)
{
  const size_t need = static_cast<size_t>(n + more) + 4;    // + 4: a vector step's padding
  if (rsq.size() >= need) return;
  const size_t size = std::max(need, 2 * rsq.size());
  for (auto *v : {&i, &j, &jj}) v->resize(size);
  for (auto *v : {&dx, &dy, &dz, &rsq, &radsum, &pull}) v->resize(size);
}

// the pairs apart within the moisture reach of this step: the attraction only, central (DESIGN
// 2), as pull = Fm / r along the pair's axis
void PairGranlabHill::attract_apart(bool update_history)
{
  const int n = apart.n;
  double *const pull = apart.pull.data();
  if (moisture == SUCTION && !bridge_on_contact && simd) {
    suction_pull_avx2();
  } else {
    const double *const radius = atom->radius;
    for (int k = 0; k < n; k++) {
      const int i = apart.i[k], j = apart.j[k];
      const double r = sqrt(apart.rsq[k]);
      const double fm = moisture_force(0.5 * (r - apart.radsum[k]), radius[i], radius[j]);
      if (bridge_on_contact && update_history) {    // a bridge holds while apart, until rupture
        history->touched(i, apart.jj[k]) = fm != 0.0;
        if (fm != 0.0) {
          double *stored = history->overlap(i, apart.jj[k]);
          stored[0] = stored[1] = stored[2] = 0.0;
        }
      }
      pull[k] = fm / r;
    }
  }
  double **f = atom->f;
  const int nlocal = atom->nlocal;
  for (int k = 0; k < n; k++) {
    if (pull[k] == 0.0) continue;
    const int i = apart.i[k], j = apart.j[k];
    const double fx = -pull[k] * apart.dx[k], fy = -pull[k] * apart.dy[k], fz = -pull[k] * apart.dz[k];
    f[i][0] += fx, f[i][1] += fy, f[i][2] += fz;
    if (j < nlocal) f[j][0] -= fx, f[j][1] -= fy, f[j][2] -= fz;
    if (evflag) ev_tally_xyz(i, j, nlocal, 0, 0.0, 0.0, fx, fy, fz, apart.dx[k], apart.dy[k], apart.dz[k]);
  }
  apart.n = 0;
}

// Models II/III (report 7.1 / 9.2) for the pairs apart, four at a time: Fm = tau pi R0^2
// exp(-s/R0) while 2s < R0, the decay as suction_decay() (table and polynomial); every pair
// through the same vector code (the last step padded), so its force does not depend on its
// place in the batch (ranks, restarts)
__attribute__((target("avx2,fma"))) void PairGranlabHill::suction_pull_avx2()
{
  const int n = apart.n, padded = (n + 3) / 4 * 4;
  double *const rsq = apart.rsq.data(), *const radsum = apart.radsum.data(), *const pull = apart.pull.data();
  for (int k = n; k < padded; k++) rsq[k] = 1.0, radsum[k] = 1.0;
  const __m256d half = _mm256_set1_pd(0.5), scale = _mm256_set1_pd(tau * M_PI);
  const __m256d per_unit = _mm256_set1_pd(DECAY_PER_UNIT), step = _mm256_set1_pd(1.0 / DECAY_PER_UNIT);
  const __m128i first = _mm_set1_epi32(0), last = _mm_set1_epi32(DECAY_LAST);
  for (int k = 0; k < padded; k += 4) {
    const __m256d rs = _mm256_loadu_pd(radsum + k);
    const __m256d r = _mm256_sqrt_pd(_mm256_loadu_pd(rsq + k));
    const __m256d r0 = _mm256_mul_pd(half, rs);
    const __m256d s = _mm256_mul_pd(half, _mm256_sub_pd(r, rs));
    const __m256d u = _mm256_div_pd(s, r0);
    const __m128i at = _mm_min_epi32(_mm_max_epi32(_mm256_cvttpd_epi32(_mm256_mul_pd(u, per_unit)), first), last);
    const __m256d d = _mm256_fnmadd_pd(_mm256_cvtepi32_pd(at), step, u);
    __m256d p = _mm256_set1_pd(DECAY_TAYLOR[DECAY_DEGREE]);
    for (int m = DECAY_DEGREE - 1; m >= 0; m--) p = _mm256_fnmadd_pd(d, p, _mm256_set1_pd(DECAY_TAYLOR[m]));
    const __m256d decay = _mm256_mul_pd(_mm256_i32gather_pd(DECAY_STEPS.data(), at, 8), p);
    const __m256d fm = _mm256_mul_pd(_mm256_mul_pd(scale, _mm256_mul_pd(r0, r0)), decay);
    const __m256d within = _mm256_cmp_pd(_mm256_add_pd(s, s), r0, _CMP_LT_OQ);
    _mm256_storeu_pd(pull + k, _mm256_div_pd(_mm256_and_pd(within, fm), r));
  }
}

// a touching pair into the batch (granlab_contact_batch.h computes the law): dx, dy, dz (i's
// centre from j's) and rsq as the sort loop found them, the pair's state and coefficients
inline void PairGranlabHill::add_contact(int i, int j, int jj, double dx, double dy, double dz, double rsq)
{
  const Motion &mi = motions[i], &mj = motions[j];
  const double ri = places[i].radius, rj = places[j].radius;
  granlab::ContactBatch &b = *batch;
  const int k = b.n++;
  const int s = history->slot(i, jj);
  const int itype = mi.type, jtype = mj.type;
  b.i[k] = i, b.j[k] = j, b.slot[k] = s;
  b.dx[k] = dx, b.dy[k] = dy, b.dz[k] = dz, b.rsq[k] = rsq;
  b.ri[k] = ri, b.rj[k] = rj, b.mi[k] = mi.mass, b.mj[k] = mj.mass;
  b.dvx[k] = mi.vx - mj.vx, b.dvy[k] = mi.vy - mj.vy, b.dvz[k] = mi.vz - mj.vz;
  b.wix[k] = mi.wx, b.wiy[k] = mi.wy, b.wiz[k] = mi.wz;
  b.wjx[k] = mj.wx, b.wjy[k] = mj.wy, b.wjz[k] = mj.wz;
  const double *stored = history->overlap_at(s);
  b.xi0[k] = stored[0], b.xi1[k] = stored[1], b.xi2[k] = stored[2];
  b.touched[k] = history->touched_at(s) ? 1.0 : 0.0;
  const std::array<double, 5> &c = coeffs[itype * (atom->ntypes + 1) + jtype];
  b.e[k] = c[0], b.g[k] = c[1], b.alpha[k] = c[2], b.shear[k] = c[3], b.mu[k] = c[4];
  // the moisture at contact: every form gives its value at zero gap for any overlap (memo eq. 10),
  // so the overlap itself (a square root) is not needed here
  b.fm[k] = moisture ? moisture_force(-1.0, ri, rj) : 0.0;
}

void PairGranlabHill::pack_atoms()
{
  const int nall = atom->nlocal + atom->nghost;
  if (static_cast<int>(places.size()) < nall) {
    places.resize(atom->nmax > nall ? atom->nmax : nall);
    motions.resize(places.size());
  }
  const double *const *const x = atom->x, *const *const v = atom->v, *const *const omega = atom->omega;
  const double *const radius = atom->radius, *const rmass = atom->rmass;
  const int *const type = atom->type;
  for (int i = 0; i < nall; i++) {
    places[i] = {x[i][0], x[i][1], x[i][2], radius[i]};
    motions[i] = {v[i][0], v[i][1], v[i][2], omega[i][0], omega[i][1], omega[i][2], rmass[i], type[i]};
  }
}

// the batch's contact law, then its forces and torques on the atoms in the order gathered, the
// overlaps stored; the pair's virial r_ij F_ij (centre to centre, as pair granular), half to each
// owned atom
void PairGranlabHill::flush_contacts(bool update_history)
{
  granlab::ContactBatch &b = *batch;
  if (b.n == 0) return;
  const granlab::ContactRules rules{tangential, coulomb_absolute, arm_shift, update->dt, update_history};
  granlab::contact_batch(b, rules, simd_contacts);
  double **f = atom->f, **torque = atom->torque;
  const int nlocal = atom->nlocal;
  for (int k = 0; k < b.n; k++) {
    const int i = b.i[k], j = b.j[k];
    f[i][0] += b.fx[k], f[i][1] += b.fy[k], f[i][2] += b.fz[k];
    torque[i][0] += b.tix[k], torque[i][1] += b.tiy[k], torque[i][2] += b.tiz[k];
    if (j < nlocal) {
      f[j][0] -= b.fx[k], f[j][1] -= b.fy[k], f[j][2] -= b.fz[k];
      torque[j][0] += b.tjx[k], torque[j][1] += b.tjy[k], torque[j][2] += b.tjz[k];
    }
    if (update_history) {
      double *stored = history->overlap_at(b.slot[k]);
      stored[0] = b.xi0[k], stored[1] = b.xi1[k], stored[2] = b.xi2[k];
      history->touched_at(b.slot[k]) = 1;
    }
    if (evflag) ev_tally_xyz(i, j, nlocal, 0, 0.0, 0.0, b.fx[k], b.fy[k], b.fz[k], b.dx[k], b.dy[k], b.dz[k]);
  }
  b.n = 0;
}

// 'bridges contact': the bridged pairs beyond the dry list, moisture only (central, on the
// owner atom; its partner holds its own entry), until the gap passes the rupture distance
void PairGranlabHill::compute_held(bool update_history)
{
  double **x = atom->x, **f = atom->f;
  double *radius = atom->radius;
  for (auto &b : history->held) {
    if (!b.alive) continue;
    const int i = b.i, j = atom->map(b.partner);
    double fm = 0.0, dx = 0.0, dy = 0.0, dz = 0.0, r = 1.0;
    if (j >= 0) {
      dx = x[i][0] - x[j][0], dy = x[i][1] - x[j][1], dz = x[i][2] - x[j][2];
      r = sqrt(dx * dx + dy * dy + dz * dz);
      fm = moisture_force(-0.5 * (radius[i] + radius[j] - r), radius[i], radius[j]);
    }
    if (fm == 0.0) {    // ruptured (or the partner beyond every ghost: further than the reach)
      if (update_history) b.alive = false;
      continue;
    }
    f[i][0] -= fm * dx / r, f[i][1] -= fm * dy / r, f[i][2] -= fm * dz / r;
    // half the pair's virial, to i alone (j given as not owned): the partner's entry tallies its half
    if (evflag)
      ev_tally_xyz(i, atom->nlocal, atom->nlocal, 0, 0.0, 0.0, -fm * dx / r, -fm * dy / r, -fm * dz / r, dx, dy, dz);
  }
}

// the central force of a pair at rest (tests and compute pair/local): Hertz minus moisture
double PairGranlabHill::single(int i, int j, int itype, int jtype, double rsq, double, double,
                               double &fforce)
{
  const double ri = atom->radius[i], rj = atom->radius[j];
  const double r = sqrt(rsq), delta = ri + rj - r;
  double fn = moisture ? -moisture_force(-0.5 * delta, ri, rj) : 0.0;
  if (delta > 0.0) fn += 4.0 / 3.0 * sqrt(ri * rj / (ri + rj)) * e_eff[itype][jtype] * delta * sqrt(delta);
  fforce = fn / r;
  return 0.0;
}
