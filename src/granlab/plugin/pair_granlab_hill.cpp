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
#include "force.h"
#include "memory.h"
#include "modify.h"
#include "neigh_list.h"
#include "neighbor.h"
#include "update.h"
#include "utils.h"

#include <algorithm>
#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;

static const char *const FORMS[] = {"none", "exponential", "suction", "bridge"};

PairGranlabHill::PairGranlabHill(LAMMPS *lmp) :
    Pair(lmp), moisture(NONE), coulomb_absolute(0), bridge_on_contact(false), fmax(0.0), rm(0.0), scr(0.0), tau(0.0), volume(0.0), theta(0.0),
    gamma(0.0), e_eff(nullptr), g_eff(nullptr), alpha(nullptr), mu(nullptr), maxrad(0.0), history(nullptr)
{
  single_enable = 1;
  restartinfo = 0;    // every granlab deck redefines its pair style
  no_virial_fdotr_compute = 1;
  finitecutflag = 1;
  beyond_contact = 1;
}

PairGranlabHill::~PairGranlabHill()
{
  if (allocated) {
    memory->destroy(setflag);
    memory->destroy(cutsq);
    memory->destroy(e_eff);
    memory->destroy(g_eff);
    memory->destroy(alpha);
    memory->destroy(mu);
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
  for (int i = 0; i < n; i++)
    for (int j = 0; j < n; j++) setflag[i][j] = 0;
}

void PairGranlabHill::settings(int narg, char **arg)
{
  moisture = NONE;
  coulomb_absolute = 0;
  bridge_on_contact = false;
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
                 "bridge V theta gamma', 'bridges reach | contact' and/or 'coulomb signed | absolute'");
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
  history->set_trigger(size_list && reach > 0.0 && !bridge_on_contact ? 0.5 * (neighbor->skin - reach) : 0.0);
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
                   "{} neighbour list; Coulomb limit on the {} normal force\n", FORMS[moisture], form,
                   moisture == NONE ? "" : (bridge_on_contact ? "bridges formed on contact, held to rupture "
                                                                "(dry list, bridged pairs beyond it held); "
                                                              : "every pair within the reach attracted; "),
                   reach,
                   neighbor->skin, size_list ? "size-based" : "per-type cut-off",
                   coulomb_absolute == 1 ? "absolute" : (coulomb_absolute == 2 ? "elastic (before moisture)" : "signed net"));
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

double PairGranlabHill::moisture_force(double s, double ri, double rj) const
{
  switch (moisture) {
    case EXPONENTIAL:    // memo eq. 10
      if (s < 0.0) return fmax;
      return s < scr ? fmax * exp(-s / rm) : 0.0;
    case SUCTION: {      // report 7.1 / 9.2: Fmax = tau pi R0^2, decay R0, while 2s < R0
      const double r0 = 0.5 * (ri + rj);
      const double f0 = tau * M_PI * r0 * r0;
      if (s < 0.0) return f0;
      return 2.0 * s < r0 ? f0 * exp(-s / r0) : 0.0;
    }
    case BRIDGE: {       // Model I; unequal spheres through the Derjaguin radius
      if (2.0 * MAX(s, 0.0) >= (1.0 + 0.5 * theta) * cbrt(volume)) return 0.0;
      return bridge_force(MAX(s, 0.0), 2.0 * ri * rj / (ri + rj));
    }
    default: return 0.0;
  }
}

void PairGranlabHill::compute(int eflag, int vflag)
{
  ev_init(eflag, vflag);
  const bool update_history = !update->setupflag;
  const double dt = update->dt;

  double **x = atom->x, **v = atom->v, **f = atom->f, **omega = atom->omega, **torque = atom->torque;
  double *radius = atom->radius, *rmass = atom->rmass;
  int *type = atom->type;
  const int nlocal = atom->nlocal;
  const double reach = moisture_reach(maxrad, maxrad);

  for (int ii = 0; ii < list->inum; ii++) {
    const int i = list->ilist[ii];
    const double ri = radius[i];
    const int *jlist = list->firstneigh[i];
    for (int jj = 0; jj < list->numneigh[i]; jj++) {
      const int j = jlist[jj] & NEIGHMASK;
      const double dx = x[i][0] - x[j][0], dy = x[i][1] - x[j][1], dz = x[i][2] - x[j][2];
      const double rj = radius[j];
      const double radsum = ri + rj;
      const double rsq = dx * dx + dy * dy + dz * dz;
      // this pair's reach (suction: its own R0), checked before any square root
      const double lim = radsum + (moisture == SUCTION ? 0.5 * radsum : reach);
      if (rsq >= lim * lim) {
        if (update_history) history->touched(i, jj) = 0;
        continue;
      }
      // 'bridges contact': a pair apart attracts only if it has touched (its flag kept while
      // apart), until the gap passes the rupture distance (fm = 0 there or beyond the reach);
      // one that has not is left before any square root
      if (bridge_on_contact && rsq >= radsum * radsum && !history->touched(i, jj)) continue;
      const double r = sqrt(rsq);
      const double nx = dx / r, ny = dy / r, nz = dz / r;    // from j to i
      const double delta = radsum - r;
      const double fm = moisture ? moisture_force(-0.5 * delta, ri, rj) : 0.0;

      if (delta <= 0.0) {    // apart: moisture only, central and attractive; the overlap is zeroed
        const bool bridged = bridge_on_contact && fm != 0.0;
        if (update_history) {
          history->touched(i, jj) = bridged;
          if (bridged) {
            double *stored = history->overlap(i, jj);
            stored[0] = stored[1] = stored[2] = 0.0;
          }
        }
        if (fm == 0.0) continue;
        const double fx = -fm * nx, fy = -fm * ny, fz = -fm * nz;
        f[i][0] += fx, f[i][1] += fy, f[i][2] += fz;
        if (j < nlocal) f[j][0] -= fx, f[j][1] -= fy, f[j][2] -= fz;
        continue;
      }
      const int itype = type[i], jtype = type[j];
      const double reff = ri * rj / radsum;
      const double meff = rmass[i] * rmass[j] / (rmass[i] + rmass[j]);
      const double kn = 4.0 / 3.0 * sqrt(reff) * e_eff[itype][jtype];
      const double kt = 8.0 * sqrt(reff) * g_eff[itype][jtype];
      const double a = alpha[itype][jtype];
      const double gn = a * sqrt(meff * kn), gt = a * sqrt(meff * kt);
      const double sd = sqrt(delta), qd = sqrt(sd);    // delta^1/2, delta^1/4

      // relative velocity of i's surface against j's at the contact point (memo eqs. 3-5)
      const double ai = ri - 0.5 * delta, aj = rj - 0.5 * delta;
      const double wx = ai * omega[i][0] + aj * omega[j][0];
      const double wy = ai * omega[i][1] + aj * omega[j][1];
      const double wz = ai * omega[i][2] + aj * omega[j][2];
      const double vrx = v[i][0] - v[j][0] - (wy * nz - wz * ny);
      const double vry = v[i][1] - v[j][1] - (wz * nx - wx * nz);
      const double vrz = v[i][2] - v[j][2] - (wx * ny - wy * nx);
      const double vn = vrx * nx + vry * ny + vrz * nz;    // > 0: separating
      const double vtx = vrx - vn * nx, vty = vry - vn * ny, vtz = vrz - vn * nz;

      // normal: Hertz + Tsuji damping (delta' = -vn), minus moisture (memo eqs. 9-10)
      const double fn = kn * delta * sd - gn * qd * vn - fm;

      // tangential overlap from the last step, rotated with the contact plane (memo eq. 2)
      double *stored = history->overlap(i, jj);
      double xi[3] = {0.0, 0.0, 0.0};
      if (history->touched(i, jj)) {
        xi[0] = stored[0], xi[1] = stored[1], xi[2] = stored[2];
        const double len = sqrt(xi[0] * xi[0] + xi[1] * xi[1] + xi[2] * xi[2]);
        if (len > 0.0) {
          const double spin = 0.5 * ((omega[i][0] + omega[j][0]) * nx + (omega[i][1] + omega[j][1]) * ny +
                                     (omega[i][2] + omega[j][2]) * nz) * dt;
          double px = xi[0] + spin * (ny * xi[2] - nz * xi[1]);
          double py = xi[1] + spin * (nz * xi[0] - nx * xi[2]);
          double pz = xi[2] + spin * (nx * xi[1] - ny * xi[0]);
          const double along = px * nx + py * ny + pz * nz;
          px -= along * nx, py -= along * ny, pz -= along * nz;
          const double plen = sqrt(px * px + py * py + pz * pz);
          const double keep = plen > 0.0 ? len / plen : 0.0;
          xi[0] = px * keep, xi[1] = py * keep, xi[2] = pz * keep;
        }
      }
      // memo eq. 11: trial force, then stick (increment) or slide (spring at the limit)
      // memo eq. 11: mu times the net normal force, none in tension ('coulomb absolute': mu |Fn|,
      // as LAMMPS granular, for comparisons)
      // ('coulomb elastic': mu times the force before the moisture, as hybrid/overlay would do)
      const double fcap = coulomb_absolute == 1 ? fabs(fn) : (coulomb_absolute == 2 ? fn + fm : fn);
      const double ftmax = fcap > 0.0 ? mu[itype][jtype] * fcap : 0.0;
      const double ks = kt * sd, gs = gt * qd;
      const double tx = -ks * xi[0] - gs * vtx, ty = -ks * xi[1] - gs * vty, tz = -ks * xi[2] - gs * vtz;
      const double tmag = sqrt(tx * tx + ty * ty + tz * tz);
      if (tmag <= ftmax) {
        xi[0] += vtx * dt, xi[1] += vty * dt, xi[2] += vtz * dt;
      } else {
        const double dmax = ftmax / ks;
        xi[0] = -dmax * tx / tmag, xi[1] = -dmax * ty / tmag, xi[2] = -dmax * tz / tmag;
      }
      // memo eq. 12: the force from the updated overlap, capped at the limit
      double ftx = -ks * xi[0] - gs * vtx, fty = -ks * xi[1] - gs * vty, ftz = -ks * xi[2] - gs * vtz;
      const double fmag = sqrt(ftx * ftx + fty * fty + ftz * ftz);
      if (fmag > ftmax) {
        const double scale = fmag > 0.0 ? ftmax / fmag : 0.0;
        ftx *= scale, fty *= scale, ftz *= scale;
      }
      if (update_history) {
        stored[0] = xi[0], stored[1] = xi[1], stored[2] = xi[2];
        history->touched(i, jj) = 1;
      }

      const double fx = fn * nx + ftx, fy = fn * ny + fty, fz = fn * nz + ftz;
      // torques from the tangential force at the contact point: arm -ai n on i, +aj n on j
      const double cx = ny * ftz - nz * fty, cy = nz * ftx - nx * ftz, cz = nx * fty - ny * ftx;
      f[i][0] += fx, f[i][1] += fy, f[i][2] += fz;
      torque[i][0] -= ai * cx, torque[i][1] -= ai * cy, torque[i][2] -= ai * cz;
      if (j < nlocal) {
        f[j][0] -= fx, f[j][1] -= fy, f[j][2] -= fz;
        torque[j][0] -= aj * cx, torque[j][1] -= aj * cy, torque[j][2] -= aj * cz;
      }
    }
  }
  compute_held(update_history);
  if (update_history) history->changed();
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
