/* granlab/body: see fix_granlab_body.h for what and why.

   fix ID group granlab/body disc R H mass M z Z [vz V]
       hertz Eeff Geff alpha mu gravity g [load v_name] [fixed yes|no]

   Eeff and Geff are the body-particle effective moduli of memo eq. 15 (one
   particle material per group); the fix uses R_eff = particle radius and
   m_eff = particle mass (memo eq. 17: the body counts as a wall in the
   contact law, its own mass enters only its equation of motion). */

#include "fix_granlab_body.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "input.h"
#include "memory.h"
#include "update.h"
#include "utils.h"
#include "variable.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;
using namespace FixConst;

namespace {
inline double dot3(const double *a, const double *b)
{
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
inline void cross3(const double *a, const double *b, double *c)
{
  c[0] = a[1] * b[2] - a[2] * b[1];
  c[1] = a[2] * b[0] - a[0] * b[2];
  c[2] = a[0] * b[1] - a[1] * b[0];
}
}    // namespace

FixGranlabBody::FixGranlabBody(LAMMPS *lmp, int narg, char **arg) :
    Fix(lmp, narg, arg), rdisc(-1.0), thick(-1.0), mass(-1.0), gravity(0.0), zbody(0.0),
    vzbody(0.0), eeff(-1.0), geff(-1.0), alpha(-1.0), mu(-1.0), fixed(0), load_var(nullptr),
    load_ivar(-1), hist(nullptr), fload(0.0), ncontact(0.0), maxoverlap(0.0), dt(0.0)
{
  int have_z = 0;
  int iarg = 3;
  auto need = [&](int n) {
    if (iarg + n >= narg) error->all(FLERR, "fix granlab/body: keyword {} needs {} values", arg[iarg], n);
  };
  while (iarg < narg) {
    if (strcmp(arg[iarg], "disc") == 0) {
      need(2);
      rdisc = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      thick = utils::numeric(FLERR, arg[iarg + 2], false, lmp);
      iarg += 3;
    } else if (strcmp(arg[iarg], "mass") == 0) {
      need(1);
      mass = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      iarg += 2;
    } else if (strcmp(arg[iarg], "z") == 0) {
      need(1);
      zbody = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      have_z = 1;
      iarg += 2;
    } else if (strcmp(arg[iarg], "vz") == 0) {
      need(1);
      vzbody = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      iarg += 2;
    } else if (strcmp(arg[iarg], "hertz") == 0) {
      need(4);
      eeff = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      geff = utils::numeric(FLERR, arg[iarg + 2], false, lmp);
      alpha = utils::numeric(FLERR, arg[iarg + 3], false, lmp);
      mu = utils::numeric(FLERR, arg[iarg + 4], false, lmp);
      iarg += 5;
    } else if (strcmp(arg[iarg], "gravity") == 0) {
      need(1);
      gravity = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      iarg += 2;
    } else if (strcmp(arg[iarg], "load") == 0) {
      need(1);
      if (strncmp(arg[iarg + 1], "v_", 2) != 0)
        error->all(FLERR, "fix granlab/body: load must be an equal-style variable v_name");
      load_var = utils::strdup(arg[iarg + 1] + 2);
      iarg += 2;
    } else if (strcmp(arg[iarg], "fixed") == 0) {
      need(1);
      fixed = utils::logical(FLERR, arg[iarg + 1], false, lmp);
      iarg += 2;
    } else {
      error->all(FLERR, "fix granlab/body: unknown keyword {}", arg[iarg]);
    }
  }
  if (rdisc <= 0.0 || thick <= 0.0) error->all(FLERR, "fix granlab/body: disc R H must be > 0");
  if (mass <= 0.0) error->all(FLERR, "fix granlab/body: mass must be > 0");
  if (!have_z) error->all(FLERR, "fix granlab/body: z (bottom-face height) is required");
  if (eeff <= 0.0 || geff <= 0.0 || alpha < 0.0 || mu < 0.0)
    error->all(FLERR, "fix granlab/body: hertz Eeff Geff alpha mu need Eeff,Geff > 0, alpha,mu >= 0");
  if (!atom->radius_flag || !atom->rmass_flag || !atom->omega_flag || !atom->torque_flag)
    error->all(FLERR, "fix granlab/body needs atom_style sphere");

  restart_global = 1;
  restart_peratom = 1;
  time_integrate = 1;
  vector_flag = 1;
  size_vector = 8;
  global_freq = 1;
  extvector = 0;

  fbody[0] = fbody[1] = fbody[2] = 0.0;
  grow_arrays(atom->nmax);
  atom->add_callback(Atom::GROW);
  atom->add_callback(Atom::RESTART);
  for (int i = 0; i < atom->nlocal; i++) set_arrays(i);

  if (comm->me == 0)
    utils::logmesg(lmp,
                   "granlab/body {}: disc R={} H={} m={} z={} vz={} Eeff={} Geff={} alpha={} "
                   "mu={} g={} load={} fixed={}\n",
                   id, rdisc, thick, mass, zbody, vzbody, eeff, geff, alpha, mu, gravity,
                   load_var ? load_var : "none", fixed);
}

FixGranlabBody::~FixGranlabBody()
{
  atom->delete_callback(id, Atom::GROW);
  atom->delete_callback(id, Atom::RESTART);
  memory->destroy(hist);
  delete[] load_var;
}

int FixGranlabBody::setmask()
{
  return INITIAL_INTEGRATE | POST_FORCE | FINAL_INTEGRATE;
}

void FixGranlabBody::init()
{
  dt = update->dt;
  if (load_var) {
    load_ivar = input->variable->find(load_var);
    if (load_ivar < 0) error->all(FLERR, "fix granlab/body: variable {} does not exist", load_var);
    if (!input->variable->equalstyle(load_ivar))
      error->all(FLERR, "fix granlab/body: variable {} is not equal-style", load_var);
  }
}

void FixGranlabBody::setup(int vflag)
{
  post_force(vflag);
}

double FixGranlabBody::total_vertical_force() const
{
  return fbody[2] - mass * gravity - fload;
}

// velocity Verlet for the body, in step with nve/sphere for the particles
void FixGranlabBody::initial_integrate(int)
{
  if (fixed) return;
  vzbody += 0.5 * dt * total_vertical_force() / mass;
  zbody += dt * vzbody;
}

void FixGranlabBody::final_integrate()
{
  if (fixed) return;
  vzbody += 0.5 * dt * total_vertical_force() / mass;
}

/* Closest point c on the solid disc to the point x; returns the signed
   distance (negative when x lies inside the disc), c is on the surface. */
double FixGranlabBody::closest_point(const double *x, double *c) const
{
  const double ztop = zbody + thick;
  const double rho = sqrt(x[0] * x[0] + x[1] * x[1]);
  const int inside = rho < rdisc && x[2] > zbody && x[2] < ztop;
  if (!inside) {
    const double rc = rho < rdisc ? rho : rdisc;
    const double s = rho > 0.0 ? rc / rho : 0.0;
    c[0] = s * x[0];
    c[1] = s * x[1];
    c[2] = x[2] < zbody ? zbody : (x[2] > ztop ? ztop : x[2]);
    const double d[3] = {x[0] - c[0], x[1] - c[1], x[2] - c[2]};
    return sqrt(dot3(d, d));
  }
  const double dbottom = x[2] - zbody, dtop = ztop - x[2], dside = rdisc - rho;
  c[0] = x[0];
  c[1] = x[1];
  c[2] = x[2];
  if (dbottom <= dtop && dbottom <= dside) {
    c[2] = zbody;
    return -dbottom;
  }
  if (dtop <= dside) {
    c[2] = ztop;
    return -dtop;
  }
  c[0] = rdisc * x[0] / rho;
  c[1] = rdisc * x[1] / rho;
  return -dside;
}

void FixGranlabBody::contact_forces()
{
  double **x = atom->x, **v = atom->v, **f = atom->f;
  double **omega = atom->omega, **torque = atom->torque;
  double *radius = atom->radius, *rmass = atom->rmass;
  int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  const double ztop = zbody + thick;

  double fsum[3] = {0.0, 0.0, 0.0};
  double count = 0.0, dmax = 0.0;

  for (int i = 0; i < nlocal; i++) {
    double *h = hist[i];
    const double r = radius[i];
    if (!(mask[i] & groupbit) || x[i][2] - r >= ztop || x[i][2] + r <= zbody ||
        x[i][0] * x[i][0] + x[i][1] * x[i][1] >= (rdisc + r) * (rdisc + r)) {
      h[0] = h[1] = h[2] = h[3] = 0.0;
      continue;
    }
    double c[3];
    const double dist = closest_point(x[i], c);
    const double delta = r - dist;    // normal overlap, memo eq. 1 and 8
    if (delta <= 0.0) {
      h[0] = h[1] = h[2] = h[3] = 0.0;    // memo eq. 11: zeroed when a gap forms
      continue;
    }
    // n: unit normal from the particle centre towards the body
    double n[3];
    if (dist > 1e-12 * r) {
      for (int k = 0; k < 3; k++) n[k] = (c[k] - x[i][k]) / dist;
    } else {
      n[0] = n[1] = 0.0;
      n[2] = 1.0;
    }
    if (dist < 0.0) {
      for (int k = 0; k < 3; k++) n[k] = -n[k];
    }
    // relative velocity of the body w.r.t. the particle at the contact point,
    // which sits mid-way in the overlap: arm a = r - delta/2 (memo eqs. 1, 3-5)
    const double arm = r - 0.5 * delta;
    double wn[3];
    cross3(omega[i], n, wn);
    double udot[3];
    for (int k = 0; k < 3; k++) udot[k] = -v[i][k] - arm * wn[k];
    udot[2] += vzbody;
    const double udn = dot3(udot, n);
    const double ddot_n = -udn;    // overlap rate, > 0 when approaching
    double us[3];
    for (int k = 0; k < 3; k++) us[k] = udot[k] - udn * n[k];

    // Hill law coefficients, memo eqs. 14-17 (R_eff = r, m_eff = particle mass)
    const double m = rmass[i];
    const double sr = sqrt(r);
    const double kn = 4.0 / 3.0 * sr * eeff;
    const double kt = 8.0 * sr * geff;
    const double gn = alpha * sqrt(m * kn);
    const double gt = alpha * sqrt(m * kt);
    const double sd = sqrt(delta), qd = sqrt(sd);

    // normal force: Hertz + Tsuji damping with d^(1/4) (DESIGN 2; memo eq. 9)
    const double fn = kn * delta * sd + gn * qd * ddot_n;

    // tangential overlap: rotate into the new contact plane (project, keep
    // length), then about the normal by the mean spin (memo eq. 2)
    double xi[3] = {0.0, 0.0, 0.0};
    if (h[3] > 0.0) {
      xi[0] = h[0];
      xi[1] = h[1];
      xi[2] = h[2];
      const double mag_old = sqrt(dot3(xi, xi));
      const double xin = dot3(xi, n);
      for (int k = 0; k < 3; k++) xi[k] -= xin * n[k];
      const double mag_new = sqrt(dot3(xi, xi));
      if (mag_new > 0.0) {
        for (int k = 0; k < 3; k++) xi[k] *= mag_old / mag_new;
      }
      const double spin = 0.5 * dot3(omega[i], n) * dt;
      double rot[3];
      const double sn[3] = {spin * n[0], spin * n[1], spin * n[2]};
      cross3(xi, sn, rot);
      for (int k = 0; k < 3; k++) xi[k] -= rot[k];
    }
    // memo eq. 11: trial force, then grow the overlap or reset it to the limit
    const double ftmax = fn > 0.0 ? mu * fn : 0.0;
    double ftrial[3];
    for (int k = 0; k < 3; k++) ftrial[k] = -kt * sd * xi[k] - gt * qd * us[k];
    const double ftrial_mag = sqrt(dot3(ftrial, ftrial));
    if (ftrial_mag <= ftmax) {
      for (int k = 0; k < 3; k++) xi[k] += us[k] * dt;
    } else {
      const double dtmax = ftmax / (kt * sd);
      for (int k = 0; k < 3; k++) xi[k] = -dtmax * ftrial[k] / ftrial_mag;
    }
    // memo eq. 12: spring + dashpot, capped at the Coulomb limit
    double ft[3];
    for (int k = 0; k < 3; k++) ft[k] = -kt * sd * xi[k] - gt * qd * us[k];
    const double ft_mag = sqrt(dot3(ft, ft));
    if (ft_mag > ftmax) {
      const double s = ft_mag > 0.0 ? ftmax / ft_mag : 0.0;
      for (int k = 0; k < 3; k++) ft[k] *= s;
    }

    // force on the body F = fn n + ft; the particle gets -F at arm a n
    double fp[3];
    for (int k = 0; k < 3; k++) {
      const double fk = fn * n[k] + ft[k];
      fsum[k] += fk;
      fp[k] = -fk;
      f[i][k] += fp[k];
    }
    double an[3] = {arm * n[0], arm * n[1], arm * n[2]};
    double tq[3];
    cross3(an, fp, tq);
    for (int k = 0; k < 3; k++) torque[i][k] += tq[k];

    h[0] = xi[0];
    h[1] = xi[1];
    h[2] = xi[2];
    h[3] = 1.0;
    count += 1.0;
    if (delta > dmax) dmax = delta;
  }

  MPI_Allreduce(fsum, fbody, 3, MPI_DOUBLE, MPI_SUM, world);
  MPI_Allreduce(&count, &ncontact, 1, MPI_DOUBLE, MPI_SUM, world);
  MPI_Allreduce(&dmax, &maxoverlap, 1, MPI_DOUBLE, MPI_MAX, world);
}

void FixGranlabBody::post_force(int)
{
  dt = update->dt;
  contact_forces();
  fload = load_ivar >= 0 ? input->variable->compute_equal(load_ivar) : 0.0;
}

// 1 z of the bottom face, 2 vz, 3-5 contact force on the body (z, x, y),
// 6 applied load (N, downward), 7 contact count, 8 largest overlap
double FixGranlabBody::compute_vector(int n)
{
  switch (n) {
    case 0: return zbody;
    case 1: return vzbody;
    case 2: return fbody[2];
    case 3: return fbody[0];
    case 4: return fbody[1];
    case 5: return fload;
    case 6: return ncontact;
    case 7: return maxoverlap;
  }
  return 0.0;
}

void FixGranlabBody::write_restart(FILE *fp)
{
  if (comm->me == 0) {
    double list[2] = {zbody, vzbody};
    int size = 2 * sizeof(double);
    fwrite(&size, sizeof(int), 1, fp);
    fwrite(list, sizeof(double), 2, fp);
  }
}

void FixGranlabBody::restart(char *buf)
{
  auto *list = (double *) buf;
  zbody = list[0];
  vzbody = list[1];
  if (comm->me == 0)
    utils::logmesg(lmp, "granlab/body {}: restored z={} vz={} from restart\n", id, zbody, vzbody);
}

void FixGranlabBody::grow_arrays(int nmax)
{
  memory->grow(hist, nmax, NHIST, "granlab/body:hist");
}

void FixGranlabBody::copy_arrays(int i, int j, int)
{
  for (int k = 0; k < NHIST; k++) hist[j][k] = hist[i][k];
}

void FixGranlabBody::set_arrays(int i)
{
  for (int k = 0; k < NHIST; k++) hist[i][k] = 0.0;
}

int FixGranlabBody::pack_exchange(int i, double *buf)
{
  for (int k = 0; k < NHIST; k++) buf[k] = hist[i][k];
  return NHIST;
}

int FixGranlabBody::unpack_exchange(int nlocal, double *buf)
{
  for (int k = 0; k < NHIST; k++) hist[nlocal][k] = buf[k];
  return NHIST;
}

int FixGranlabBody::pack_restart(int i, double *buf)
{
  buf[0] = NHIST + 1;
  for (int k = 0; k < NHIST; k++) buf[k + 1] = hist[i][k];
  return NHIST + 1;
}

void FixGranlabBody::unpack_restart(int nlocal, int nth)
{
  double **extra = atom->extra;
  int m = 0;
  for (int i = 0; i < nth; i++) m += static_cast<int>(extra[nlocal][m]);
  m++;
  for (int k = 0; k < NHIST; k++) hist[nlocal][k] = extra[nlocal][m++];
}

int FixGranlabBody::size_restart(int)
{
  return NHIST + 1;
}

int FixGranlabBody::maxsize_restart()
{
  return NHIST + 1;
}

double FixGranlabBody::memory_usage()
{
  return (double) atom->nmax * NHIST * sizeof(double);
}
