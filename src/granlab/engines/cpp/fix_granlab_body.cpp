/* granlab/body: see fix_granlab_body.h for what and why.

   fix ID group granlab/body disc R H | cone Rrod apex_deg Rtip | plane | cylinder Rc
       mass M z Z [vz V] [axis X Y] hertz Eeff Geff alpha mu gravity g
       [load v_name] [fixed yes|no] [guard F] [floor Zf] [tangential memo|incremental|demp]
       [geometry memo|lammps] [coulomb signed|absolute] [moisture none|pair] [near yes|no]
   fix_modify ID hammer M Rface Eh alpha speed | hammer off

   z is the bottom face of a disc, the lowest point of the cone's tip, the
   height of a plane (particles above it). plane and cylinder (the inside of
   a vertical cylinder of radius Rc on the axis) are the container's walls:
   held in place, flat in the contact law (memo eq. 17, R_eff = particle
   radius), their reactions summed only when a deck asks for them. The
   hammer (report Appendix B) is armed touching the anvil, moving down at
   speed (its free-fall speed after the drop height); its Hertz contact with
   the anvil uses Rface and the steel-steel modulus Eh, the memo's damping
   with alpha and the pair's reduced mass, and its force is the load.
   floor: the run stops with an error when z falls below Zf (the cone-rod
   reaching the container base makes the test meaningless).

   Eeff and Geff are the body-particle effective moduli of memo eq. 15 (one
   particle material per group); the fix uses R_eff = particle radius and
   m_eff = particle mass (memo eq. 17: the body counts as a wall in the
   contact law, its own mass enters only its equation of motion).
   moisture pair: the body's contacts take pair granlab/hill's moisture term
   (its form, reach, bridges and Coulomb rule), as the report's PFC3D macros
   give the moisture parameters to every contact, ball-wall included
   (report Appendix C, memo Table 1); none (default): dry.
   near yes (default): each step the body looks only at the particles found within its reach
   plus two neighbour skins at the last list build; no: at every particle (the same motion to
   the last bit, tests/test_bodies.py). */

#include "fix_granlab_body.h"
#include "granlab_tangential.h"
#include "pair_granlab_hill.h"

#include "atom.h"
#include "comm.h"
#include "error.h"
#include "force.h"
#include "input.h"
#include "memory.h"
#include "neighbor.h"
#include "update.h"
#include "utils.h"
#include "variable.h"

#include <cmath>
#include <cstring>

using namespace LAMMPS_NS;
using namespace FixConst;

namespace {
const char *const SHAPES[] = {"disc", "cone", "plane", "cylinder"};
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
    Fix(lmp, narg, arg), shape(-1), rdisc(-1.0), thick(-1.0), rrod(-1.0), theta(-1.0), rtip(-1.0),
    rcyl(-1.0), ax(0.0), ay(0.0), mass(-1.0), gravity(0.0), zbody(0.0), vzbody(0.0), eeff(-1.0), geff(-1.0),
    alpha(-1.0), mu(-1.0), tangential(granlab::MEMO), arm_shift(0.5), coulomb_absolute(0), moist(0), hill(nullptr), fixed(0), load_var(nullptr), load_ivar(-1), hist(nullptr), fload(0.0),
    ncontact(0.0), maxoverlap(0.0), maxfraction(0.0), guard(0.0), floor(0.0), has_floor(0), work(0.0), load_start(0.0),
    dt(0.0), hammer_on(0),
    hmass(0.0), hkn(0.0), halpha(0.0), hgap(0.0), hvz(0.0), near_built(-1), near_nlocal(-1), near_z(0.0), every_particle(false)
{
  int have_z = 0;
  int iarg = 3;
  auto need = [&](int n) {
    if (iarg + n >= narg) error->all(FLERR, "fix granlab/body: keyword {} needs {} values", arg[iarg], n);
  };
  // a keyword of two choices: true for the second
  auto either = [&](const char *first, const char *second, const char *what) {
    need(1);
    const char *value = arg[iarg + 1];
    if (strcmp(value, first) != 0 && strcmp(value, second) != 0)
      error->all(FLERR, "fix granlab/body: {} must be {}", arg[iarg], what);
    iarg += 2;
    return strcmp(value, second) == 0;
  };
  while (iarg < narg) {
    if (strcmp(arg[iarg], "disc") == 0) {
      need(2);
      shape = DISC;
      rdisc = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      thick = utils::numeric(FLERR, arg[iarg + 2], false, lmp);
      iarg += 3;
    } else if (strcmp(arg[iarg], "cone") == 0) {
      need(3);
      shape = CONE;
      rrod = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      theta = 0.5 * utils::numeric(FLERR, arg[iarg + 2], false, lmp) * M_PI / 180.0;
      rtip = utils::numeric(FLERR, arg[iarg + 3], false, lmp);
      iarg += 4;
    } else if (strcmp(arg[iarg], "plane") == 0) {
      shape = PLANE;
      iarg += 1;
    } else if (strcmp(arg[iarg], "cylinder") == 0) {
      need(1);
      shape = CYLINDER;
      rcyl = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      iarg += 2;
    } else if (strcmp(arg[iarg], "axis") == 0) {
      need(2);
      ax = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      ay = utils::numeric(FLERR, arg[iarg + 2], false, lmp);
      iarg += 3;
    } else if (strcmp(arg[iarg], "floor") == 0) {
      need(1);
      floor = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      has_floor = 1;
      iarg += 2;
    } else if (strcmp(arg[iarg], "guard") == 0) {
      need(1);
      guard = utils::numeric(FLERR, arg[iarg + 1], false, lmp);
      iarg += 2;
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
    } else if (strcmp(arg[iarg], "tangential") == 0) {
      need(1);
      tangential = granlab::tangential_rule(arg[iarg + 1]);
      if (tangential < 0)
        error->all(FLERR, "fix granlab/body: tangential must be memo, incremental or demp");
      iarg += 2;
    } else if (strcmp(arg[iarg], "geometry") == 0) {
      arm_shift = either("lammps", "memo", "memo (arm r - delta/2, overlap turned with the spin) or lammps "
                                           "(fix wall/gran's: arm r, overlap only projected)") ? 0.5 : 0.0;
    } else if (strcmp(arg[iarg], "coulomb") == 0) {
      coulomb_absolute = either("signed", "absolute", "signed (memo eq. 11) or absolute (fix wall/gran's)");
    } else if (strcmp(arg[iarg], "moisture") == 0) {
      moist = either("none", "pair", "none (dry body contacts) or pair (pair granlab/hill's moisture term on "
                                     "them too)");
    } else if (strcmp(arg[iarg], "near") == 0) {
      every_particle = !either("no", "yes", "yes (the particles within reach + 2 skins at each list build) or no "
                                            "(every particle at every step)");
    } else if (strcmp(arg[iarg], "fixed") == 0) {
      need(1);
      fixed = utils::logical(FLERR, arg[iarg + 1], false, lmp);
      iarg += 2;
    } else {
      error->all(FLERR, "fix granlab/body: unknown keyword {}", arg[iarg]);
    }
  }
  if (shape < 0)
    error->all(FLERR, "fix granlab/body: give a shape, disc R H, cone Rrod apex_deg Rtip, plane or cylinder Rc");
  if (shape == CYLINDER && rcyl <= 0.0) error->all(FLERR, "fix granlab/body: cylinder Rc must be > 0");
  if (wall()) {    // the container: held in place, no mass of its own in the law
    fixed = 1;
    if (mass <= 0.0) mass = 1.0;
  }
  if (shape == DISC && (rdisc <= 0.0 || thick <= 0.0))
    error->all(FLERR, "fix granlab/body: disc R H must be > 0");
  if (shape == CONE && (rrod <= 0.0 || rtip <= 0.0 || rtip >= rrod || theta <= 0.0 || theta >= 0.5 * M_PI))
    error->all(FLERR, "fix granlab/body: cone needs Rrod > Rtip > 0 and 0 < apex_deg < 180");
  if (mass <= 0.0) error->all(FLERR, "fix granlab/body: mass must be > 0");
  if (fixed && has_floor) error->all(FLERR, "fix granlab/body: a body held in place has no floor to reach");
  if (!have_z) error->all(FLERR, "fix granlab/body: z (bottom-face height) is required");
  if (eeff <= 0.0 || geff <= 0.0 || alpha < 0.0 || mu < 0.0)
    error->all(FLERR, "fix granlab/body: hertz Eeff Geff alpha mu need Eeff,Geff > 0, alpha,mu >= 0");
  if (!atom->radius_flag || !atom->rmass_flag || !atom->omega_flag || !atom->torque_flag)
    error->all(FLERR, "fix granlab/body needs atom_style sphere");

  restart_global = 1;
  restart_peratom = 1;
  // the body's own coordinate is integrated here; the atoms stay with nve/sphere, so the fix
  // does not claim them (time_integrate = 1 would warn "integrated more than once")
  time_integrate = 0;
  vector_flag = 1;
  size_vector = 14;
  global_freq = 1;
  extvector = 0;

  fbody[0] = fbody[1] = fbody[2] = 0.0;
  for (double &l : local) l = 0.0;
  reduced = true;
  grow_arrays(atom->nmax);
  atom->add_callback(Atom::GROW);
  atom->add_callback(Atom::RESTART);
  for (int i = 0; i < atom->nlocal; i++) set_arrays(i);

  if (comm->me == 0)
    utils::logmesg(lmp,
                   "granlab/body {}: {} R={} H={} apex={} Rtip={} axis=({},{}) m={} z={} vz={} "
                   "Eeff={} Geff={} alpha={} mu={} g={} load={} fixed={} guard={} moisture={}\n",
                   id, SHAPES[shape], shape == DISC ? rdisc : (shape == CYLINDER ? rcyl : rrod), thick,
                   2.0 * theta * 180.0 / M_PI, rtip, ax, ay, mass, zbody, vzbody, eeff, geff, alpha,
                   mu, gravity, load_var ? load_var : "none", fixed, guard, moist ? "pair" : "none");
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
  hill = nullptr;
  if (moist) {
    hill = dynamic_cast<PairGranlabHill *>(force->pair_match("granlab/hill", 1));
    if (!hill)
      error->all(FLERR, "fix granlab/body {}: 'moisture pair' needs pair_style granlab/hill (the moisture "
                 "term is its); use 'moisture none' with another pair style", id);
    if (!hill->moist()) hill = nullptr;    // a dry stage: nothing to add
  }
  if (load_var) {
    load_ivar = input->variable->find(load_var);
    if (load_ivar < 0) error->all(FLERR, "fix granlab/body: variable {} does not exist", load_var);
    if (!input->variable->equalstyle(load_ivar))
      error->all(FLERR, "fix granlab/body: variable {} is not equal-style", load_var);
  }
}

void FixGranlabBody::setup(int vflag)
{
  near_built = -1;    // a run's setup may follow moved, added or removed particles
  post_force(vflag);
}

double FixGranlabBody::total_vertical_force() const
{
  return fbody[2] - mass * gravity - fload;
}

// velocity Verlet for the body (and hammer), in step with nve/sphere for the particles
void FixGranlabBody::initial_integrate(int)
{
  if (hammer_on) hvz += 0.5 * dt * (fload / hmass - gravity);
  load_start = fload;
  if (!fixed) {
    vzbody += 0.5 * dt * total_vertical_force() / mass;
    zbody += dt * vzbody;
  }
  if (hammer_on) hgap += dt * (hvz - (fixed ? 0.0 : vzbody));
}

void FixGranlabBody::final_integrate()
{
  if (hammer_on) hvz += 0.5 * dt * (fload / hmass - gravity);
  if (fixed) return;
  // the load's work over the step: its mean over the step times the body's displacement, which
  // the mid-step velocity gives exactly (velocity Verlet: dz = vz(n+1/2) dt); the load pushes down
  work -= 0.5 * (load_start + fload) * vzbody * dt;
  vzbody += 0.5 * dt * total_vertical_force() / mass;
}

/* Hammer on anvil: Hertz + the memo's d^(1/4) damping (DESIGN 2) with the
   reduced mass of hammer and body; compression only. */
double FixGranlabBody::hammer_force() const
{
  if (!hammer_on || hgap >= 0.0) return 0.0;
  const double d = -hgap;
  const double ddot = (fixed ? 0.0 : vzbody) - hvz;    // overlap rate
  const double meff = fixed ? hmass : hmass * mass / (hmass + mass);
  const double gn = halpha * sqrt(meff * hkn);
  const double f = hkn * d * sqrt(d) + gn * sqrt(sqrt(d)) * ddot;
  return f > 0.0 ? f : 0.0;
}

int FixGranlabBody::modify_param(int narg, char **arg)
{
  if (strcmp(arg[0], "hammer") != 0) return 0;
  if (narg >= 2 && strcmp(arg[1], "off") == 0) {
    hammer_on = 0;
    return 2;
  }
  if (narg < 6) error->all(FLERR, "fix_modify {} hammer needs M Rface Eh alpha speed, or off", id);
  hmass = utils::numeric(FLERR, arg[1], false, lmp);
  const double rface = utils::numeric(FLERR, arg[2], false, lmp);
  const double eh = utils::numeric(FLERR, arg[3], false, lmp);
  halpha = utils::numeric(FLERR, arg[4], false, lmp);
  const double speed = utils::numeric(FLERR, arg[5], false, lmp);
  if (hmass <= 0.0 || rface <= 0.0 || eh <= 0.0 || halpha < 0.0)
    error->all(FLERR, "fix_modify {} hammer: M, Rface, Eh must be > 0 and alpha >= 0", id);
  hkn = 4.0 / 3.0 * sqrt(rface) * eh;    // memo eq. 14 with the face curvature
  hgap = 0.0;
  hvz = (fixed ? 0.0 : vzbody) - speed;
  hammer_on = 1;
  if (comm->me == 0)
    utils::logmesg(lmp, "granlab/body {}: hammer M={} Rface={} Eh={} alpha={} at {} m/s\n", id, hmass,
                   rface, eh, halpha, speed);
  return 6;
}

/* Signed distance from the point x to the body surface (negative inside),
   the outward normal nout at the closest surface point, and the surface's
   radius of curvature rbody for the contact law (0 = a wall face: R_eff is
   the particle radius; DESIGN 2). */
double FixGranlabBody::surface(const double *x, double *nout, double &rbody) const
{
  const double p[3] = {x[0] - ax, x[1] - ay, x[2]};
  const double rho = sqrt(p[0] * p[0] + p[1] * p[1]);
  rbody = 0.0;
  if (shape == PLANE) {    // the base: particles above z
    nout[0] = nout[1] = 0.0;
    nout[2] = 1.0;
    return p[2] - zbody;
  }
  if (shape == CYLINDER) {    // the inside of the container's side wall, normal towards the axis
    const double inv = rho > 0.0 ? 1.0 / rho : 0.0;
    nout[0] = -p[0] * inv;
    nout[1] = -p[1] * inv;
    nout[2] = 0.0;
    return rcyl - rho;
  }
  return shape == DISC ? disc_surface(p, rho, nout) : cone_surface(p, rho, nout, rbody);
}

double FixGranlabBody::disc_surface(const double *p, double rho, double *nout) const
{
  const double ztop = zbody + thick;
  const double er[2] = {rho > 0.0 ? p[0] / rho : 1.0, rho > 0.0 ? p[1] / rho : 0.0};
  if (rho < rdisc && p[2] > zbody && p[2] < ztop) {    // inside: nearest face
    const double dbottom = p[2] - zbody, dtop = ztop - p[2], dside = rdisc - rho;
    nout[0] = nout[1] = nout[2] = 0.0;
    if (dbottom <= dtop && dbottom <= dside) {
      nout[2] = -1.0;
      return -dbottom;
    }
    if (dtop <= dside) {
      nout[2] = 1.0;
      return -dtop;
    }
    nout[0] = er[0];
    nout[1] = er[1];
    return -dside;
  }
  const double rc = rho < rdisc ? rho : rdisc;
  const double c[3] = {rc * er[0], rc * er[1], p[2] < zbody ? zbody : (p[2] > ztop ? ztop : p[2])};
  double d[3] = {p[0] - c[0], p[1] - c[1], p[2] - c[2]};
  const double dist = sqrt(dot3(d, d));
  if (dist > 0.0) {
    for (int k = 0; k < 3; k++) nout[k] = d[k] / dist;
  } else {
    nout[0] = nout[1] = 0.0;
    nout[2] = p[2] <= zbody ? -1.0 : 1.0;
  }
  return dist;
}

/* Cone-rod profile in the (rho, z) half-plane (report 4.3.3): tip sphere of
   centre zc = z + rtip, tangent to the cone of half-angle theta whose apex
   lies at za = zc - rtip / sin(theta); the cone meets the rod at
   zb = za + rrod / tan(theta). t is the coordinate along the cone's
   generatrix from the apex: t < t1 is the sphere's, t1..t2 the cone's. */
double FixGranlabBody::cone_surface(const double *p, double rho, double *nout, double &rbody) const
{
  const double st = sin(theta), ct = cos(theta);
  const double zc = zbody + rtip;
  const double za = zc - rtip / st;
  const double zb = za + rrod * ct / st;
  const double t = rho * st + (p[2] - za) * ct;
  const double t1 = rtip * ct / st, t2 = rrod / st;
  const double er[2] = {rho > 0.0 ? p[0] / rho : 1.0, rho > 0.0 ? p[1] / rho : 0.0};
  if (t < t1) {    // tip sphere: normal along the line of centres
    const double d[3] = {p[0], p[1], p[2] - zc};
    const double dist = sqrt(dot3(d, d));
    if (dist > 0.0) {
      for (int k = 0; k < 3; k++) nout[k] = d[k] / dist;
    } else {
      nout[0] = nout[1] = 0.0;
      nout[2] = -1.0;
    }
    rbody = rtip;
    return dist - rtip;
  }
  if (t <= t2) {    // cone face: normal perpendicular to the cone surface
    nout[0] = ct * er[0];
    nout[1] = ct * er[1];
    nout[2] = -st;
    return rho * ct - (p[2] - za) * st;
  }
  if (p[2] >= zb) {    // rod
    nout[0] = er[0];
    nout[1] = er[1];
    nout[2] = 0.0;
    return rho - rrod;
  }
  // the rim where cone meets rod
  const double d[3] = {p[0] - rrod * er[0], p[1] - rrod * er[1], p[2] - zb};
  const double dist = sqrt(dot3(d, d));
  for (int k = 0; k < 3; k++) nout[k] = dist > 0.0 ? d[k] / dist : 0.0;
  return dist;
}

// quick rejection: the particle cannot touch the body's bounding cylinder
int FixGranlabBody::out_of_reach(const double *x, double r) const
{
  const double dx = x[0] - ax, dy = x[1] - ay;
  if (shape == PLANE) return x[2] - r >= zbody;
  if (shape == CYLINDER) {
    const double inner = rcyl - r;
    return inner > 0.0 && dx * dx + dy * dy <= inner * inner;
  }
  const double reach = (shape == DISC ? rdisc : rrod) + r;
  if (dx * dx + dy * dy >= reach * reach) return 1;
  if (x[2] + r <= zbody) return 1;
  return shape == DISC && x[2] - r >= zbody + thick;    // the rod reaches up through the box
}

// a particle apart from the body within the moisture reach: the attraction alone, along the
// normal through the particle's centre (no torque), pulling it towards the body and back
void FixGranlabBody::attract(int i, const double *nout, double fm, double *fsum) const
{
  double **f = atom->f;
  for (int k = 0; k < 3; k++) {
    f[i][k] -= fm * nout[k];
    fsum[k] += fm * nout[k];
  }
}

// Between two neighbour-list builds no particle moves more than a skin from where it was at a
// build in between (half a skin from the last build, LAMMPS's 'check yes'), and the body is
// followed to half a skin: a particle beyond reach + 2 skins of the body when the list is made
// cannot touch it before the next one, nor hold a bridge to it. Its history is zeroed once, here,
// as the loop over every particle would zero it at each step (memo eq. 11).
void FixGranlabBody::find_near()
{
  double **x = atom->x, *radius = atom->radius;
  int *mask = atom->mask;
  const int nlocal = atom->nlocal;
  const double margin = 2.0 * neighbor->skin;
  near.clear();
  for (int i = 0; i < nlocal; i++) {
    const double r = radius[i];
    const double reach = hill ? hill->body_moisture_reach(r) : 0.0;
    if ((mask[i] & groupbit) && (every_particle || !out_of_reach(x[i], r + reach + margin))) {
      near.push_back(i);
    } else {
      double *h = hist[i];
      h[0] = h[1] = h[2] = h[3] = 0.0;
    }
  }
  near_built = neighbor->lastcall;
  near_nlocal = nlocal;
  near_z = zbody;
}

void FixGranlabBody::contact_forces()
{
  double **x = atom->x, **v = atom->v, **f = atom->f;
  double **omega = atom->omega, **torque = atom->torque;
  double *radius = atom->radius, *rmass = atom->rmass;
  int *mask = atom->mask;

  double fsum[3] = {0.0, 0.0, 0.0};
  double count = 0.0, dmax[2] = {0.0, 0.0};
  // a run's setup computes the forces of the current state without advancing the tangential
  // history by a step (as pair granular and fix wall/gran do): every 'run' would add one
  const bool advance = !update->setupflag;

  if (near_built < 0 || near_built != neighbor->lastcall || near_nlocal != atom->nlocal ||
      fabs(zbody - near_z) > 0.5 * neighbor->skin)
    find_near();
  for (const int i : near) {
    double *h = hist[i];
    const double r = radius[i];
    const double reach = hill ? hill->body_moisture_reach(r) : 0.0;
    if (!(mask[i] & groupbit) || out_of_reach(x[i], r + reach)) {
      if (advance) h[0] = h[1] = h[2] = h[3] = 0.0;
      continue;
    }
    double nout[3], rbody;
    const double dist = surface(x[i], nout, rbody);
    const double delta = r - dist;    // normal overlap, memo eq. 1 and 8
    // moisture at half the surface gap, s = -delta/2 (memo eq. 10); 'bridges contact': apart only
    // while the bridge formed at contact holds (h[3] kept set, the tangential overlap zero)
    const bool bridged = hill && (!hill->bridges_held() || h[3] > 0.0 || delta > 0.0);
    const double fm = bridged && delta > -reach ? hill->body_moisture_force(-0.5 * delta, r, rbody) : 0.0;
    if (delta <= 0.0) {
      if (advance) {    // memo eq. 11: zeroed when a gap forms
        h[0] = h[1] = h[2] = 0.0;
        h[3] = hill && hill->bridges_held() && fm != 0.0 ? 1.0 : 0.0;
      }
      if (fm != 0.0) attract(i, nout, fm, fsum);
      continue;
    }
    // n: unit normal from the particle centre towards the body
    const double n[3] = {-nout[0], -nout[1], -nout[2]};
    // relative velocity of the body w.r.t. the particle at the contact point,
    // which sits mid-way in the overlap: arm a = r - delta/2 (memo eqs. 1, 3-5; 'geometry lammps': r)
    const double arm = r - arm_shift * delta;
    double wn[3];
    cross3(omega[i], n, wn);
    double udot[3];
    for (int k = 0; k < 3; k++) udot[k] = -v[i][k] - arm * wn[k];
    udot[2] += vzbody;
    const double udn = dot3(udot, n);
    const double ddot_n = -udn;    // overlap rate, > 0 when approaching
    double us[3];
    for (int k = 0; k < 3; k++) us[k] = udot[k] - udn * n[k];

    // Hill law coefficients, memo eqs. 14-17 (m_eff = particle mass; R_eff = r
    // for a face, r rtip / (r + rtip) on the cone's tip sphere)
    const double m = rmass[i];
    const double sr = sqrt(rbody > 0.0 ? r * rbody / (r + rbody) : r);
    const double kn = 4.0 / 3.0 * sr * eeff;
    const double kt = 8.0 * sr * geff;
    const double gn = alpha * sqrt(m * kn);
    const double gt = alpha * sqrt(m * kt);
    const double sd = sqrt(delta), qd = sqrt(sd);

    // normal force: Hertz + Tsuji damping with d^(1/4) minus the moisture (DESIGN 2; memo eqs. 9-10)
    const double fn = kn * delta * sd + gn * qd * ddot_n - fm;

    // tangential overlap: rotated into the new contact plane (project, keep length), then about
    // the normal by the mean spin (memo eq. 2; not for the demp rule, which sums its increments
    // unrotated); a setup takes the stored overlap as it is (the force the last step ended with)
    double xi[3] = {0.0, 0.0, 0.0};
    if (h[3] > 0.0) {
      xi[0] = h[0];
      xi[1] = h[1];
      xi[2] = h[2];
    }
    if (h[3] > 0.0 && advance && granlab::rotates(tangential)) {
      // memo eq. 2 in its order: into the new contact plane (length kept), then about the normal
      // by the spin (pair granlab/hill turns first, then projects: the same to first order)
      const double mag_old = sqrt(dot3(xi, xi));
      const double xin = dot3(xi, n);
      for (int k = 0; k < 3; k++) xi[k] -= xin * n[k];
      const double mag_new = sqrt(dot3(xi, xi));
      if (mag_new > 0.0) {
        for (int k = 0; k < 3; k++) xi[k] *= mag_old / mag_new;
      }
      const double spin = arm_shift > 0.0 ? 0.5 * dot3(omega[i], n) * dt : 0.0;    // (lammps: no spin turn)
      double rot[3];
      const double sn[3] = {spin * n[0], spin * n[1], spin * n[2]};
      cross3(xi, sn, rot);
      for (int k = 0; k < 3; k++) xi[k] -= rot[k];
    }
    // memo eqs. 11-12 (or the rule asked for), the Coulomb limit on the net normal force (or the
    // elastic one, as the pair has it: moisture.friction_force)
    const double fnc = hill && hill->coulomb_on_elastic() ? fn + fm : fn;
    const double fcap = coulomb_absolute ? fabs(fnc) : fnc;
    const double ftmax = fcap > 0.0 ? mu * fcap : 0.0;
    double ft[3];
    granlab::tangential_force(tangential, xi, n, us, kt * sd, gt * qd, ftmax, dt, advance, ft);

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

    if (advance) {
      h[0] = xi[0];
      h[1] = xi[1];
      h[2] = xi[2];
      h[3] = 1.0;
    }
    count += 1.0;
    if (delta > dmax[0]) dmax[0] = delta;
    if (delta / r > dmax[1]) dmax[1] = delta / r;
  }

  local[0] = fsum[0], local[1] = fsum[1], local[2] = fsum[2], local[3] = count;
  local[4] = dmax[0], local[5] = dmax[1];
  reduced = false;
  if (fixed) {
    // a body held in place (the container's walls): its reaction is summed over the ranks only
    // when a deck asks for it (compute_vector); each rank checks its own particles
    if (guard > 0.0 && dmax[1] > guard)
      error->one(FLERR,
                 "granlab/body {}: unstable: a particle overlaps the body by {:.3g} of its radius at "
                 "step {} (limit {}); lower the time step",
                 id, dmax[1], update->ntimestep, guard);
    return;
  }
  reduce();
  if (has_floor && zbody < floor)
    error->all(FLERR,
               "granlab/body {}: reached the container base (z = {:.4g} m < {} m) at step {}: the bed "
               "is too shallow for this test; add particles (mixture.count) or use fewer blows",
               id, zbody, floor, update->ntimestep);
  if (guard > 0.0 && maxfraction > guard)
    error->all(FLERR,
               "granlab/body {}: unstable: a particle overlaps the body by {:.3g} of its radius at "
               "step {} (limit {}); lower the time step",
               id, maxfraction, update->ntimestep, guard);
}

// the step's contact sums and maxima over all ranks: two reductions, each a synchronisation
void FixGranlabBody::reduce()
{
  if (reduced) return;
  double sall[4], dall[2];
  MPI_Allreduce(local, sall, 4, MPI_DOUBLE, MPI_SUM, world);
  MPI_Allreduce(local + 4, dall, 2, MPI_DOUBLE, MPI_MAX, world);
  fbody[0] = sall[0];
  fbody[1] = sall[1];
  fbody[2] = sall[2];
  ncontact = sall[3];
  maxoverlap = dall[0];
  maxfraction = dall[1];
  reduced = true;
}

void FixGranlabBody::post_force(int)
{
  dt = update->dt;
  contact_forces();
  if (hammer_on)
    fload = hammer_force();
  else
    fload = load_ivar >= 0 ? input->variable->compute_equal(load_ivar) : 0.0;
}

// 1 z (disc bottom face, cone tip), 2 vz, 3-5 contact force on the body
// (z, x, y), 6 applied load (N, downward), 7 contact count, 8 largest
// overlap (m), 9 largest overlap / particle radius, 10 work of the load (J),
// 11 hammer gap (m), 12 hammer vz, 13 kinetic energy of body and hammer,
// 14 their potential energy m g z
double FixGranlabBody::compute_vector(int n)
{
  // the names are granlab.bodies.BODY_VECTOR's (one case per name, in order)
  if (n == 2 || n == 3 || n == 4 || n == 6 || n == 7 || n == 8) reduce();
  switch (n) {
    case 0: return zbody;    // z
    case 1: return vzbody;    // vz
    case 2: return fbody[2];    // force
    case 3: return fbody[0];    // force_x
    case 4: return fbody[1];    // force_y
    case 5: return fload;    // load
    case 6: return ncontact;    // contacts
    case 7: return maxoverlap;    // max_overlap
    case 8: return maxfraction;    // max_overlap_fraction
    case 9: return work;    // load_work
    case 10: return hammer_on ? hgap : 0.0;    // hammer_gap
    case 11: return hammer_on ? hvz : 0.0;    // hammer_vz
    case 12: return 0.5 * mass * vzbody * vzbody + (hammer_on ? 0.5 * hmass * hvz * hvz : 0.0);    // kinetic_energy
    case 13: return gravity * (mass * zbody + (hammer_on ? hmass * (zbody + hgap) : 0.0));    // potential_energy
  }
  return 0.0;
}

static constexpr int NGLOBAL = 9;    // z, vz, work, hammer: on, M, kn, alpha, gap, vz

void FixGranlabBody::write_restart(FILE *fp)
{
  if (comm->me == 0) {
    double list[NGLOBAL] = {zbody, vzbody, work, (double) hammer_on, hmass, hkn, halpha, hgap, hvz};
    int size = NGLOBAL * sizeof(double);
    fwrite(&size, sizeof(int), 1, fp);
    fwrite(list, sizeof(double), NGLOBAL, fp);
  }
}

void FixGranlabBody::restart(char *buf)
{
  auto *list = (double *) buf;
  zbody = list[0];
  vzbody = list[1];
  work = list[2];
  hammer_on = (int) list[3];
  hmass = list[4];
  hkn = list[5];
  halpha = list[6];
  hgap = list[7];
  hvz = list[8];
  if (comm->me == 0)
    utils::logmesg(lmp, "granlab/body {}: restored z={} vz={} hammer={} from restart\n", id, zbody, vzbody,
                   hammer_on);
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
