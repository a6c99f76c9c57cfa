/* granlab: the Hill contact law (memo eqs. 1-16, report Appendix D) over a batch of touching
   pairs at once, in arrays, so that the compiler computes several contacts per instruction
   (pair granlab/hill gathers the batch, this computes it, the pair scatters the forces).

   The same law, rules and order of operations as granlab_tangential.h (which fix granlab/body
   uses one contact at a time): every choice is a select, not a branch, so each contact gets
   exactly the numbers the one-at-a-time code gives it. No fused multiply-add is generated (the
   AVX2 build has no FMA): the vector and scalar builds round alike. */

#ifndef GRANLAB_CONTACT_BATCH_H
#define GRANLAB_CONTACT_BATCH_H

#include "granlab_tangential.h"

#include <cmath>

namespace granlab {

// one batch of touching pairs; in: separation d = x_i - x_j, its square, radii, masses,
// velocity difference v_i - v_j, spins, the stored overlap, touched flag (1/0), the pair of
// types' E_eff, G_eff, alpha, sqrt(kt/kn), mu and the moisture at contact; out: force on i,
// torques on i and j, the overlap to store
struct ContactBatch {
  // 64 pairs: the batch's 39 arrays (19 KB) stay in the first-level data cache between the
  // gather, the law and the scatter; 256 (77 KB) did not, and cost 1.4 x the pair time
  static constexpr int SIZE = 64;
  int n = 0;
  int i[SIZE], j[SIZE], slot[SIZE];
  double dx[SIZE], dy[SIZE], dz[SIZE], rsq[SIZE], ri[SIZE], rj[SIZE], mi[SIZE], mj[SIZE];
  double dvx[SIZE], dvy[SIZE], dvz[SIZE], wix[SIZE], wiy[SIZE], wiz[SIZE], wjx[SIZE], wjy[SIZE], wjz[SIZE];
  double xi0[SIZE], xi1[SIZE], xi2[SIZE], touched[SIZE];
  double e[SIZE], g[SIZE], alpha[SIZE], shear[SIZE], mu[SIZE], fm[SIZE];
  double fx[SIZE], fy[SIZE], fz[SIZE], tix[SIZE], tiy[SIZE], tiz[SIZE], tjx[SIZE], tjy[SIZE], tjz[SIZE];
};

// what is the same for every contact of a step
struct ContactRules {
  int tangential;          // MEMO, INCREMENTAL, DEMP
  int coulomb;             // 0: mu max(Fn, 0); 1: mu |Fn|; 2: mu max(Fn + Fm, 0)
  double arm_shift;        // velocity arms r - arm_shift delta (0.5 memo eq. 1; 0 LAMMPS granular)
  double dt;
  bool advance;            // a time step (not a run's setup): the overlaps advance
};

// ADVANCE: a time step (the overlaps advance), not a run's setup; the rule and this as template
// arguments leave the loop without branches (the compiler vectorises only such loops)
template <int RULE, bool ADVANCE>
inline __attribute__((always_inline)) void contact_batch_body(ContactBatch &b, const ContactRules &c)
{
  const int n = b.n;
  const double dt = c.dt, shift = c.arm_shift;
  const double spin_on = shift > 0.0 ? 1.0 : 0.0;    // geometry lammps: the overlap only projected
  constexpr bool turn = ADVANCE && RULE != DEMP;      // rotates(RULE)
  constexpr bool advance = ADVANCE;
  // the Coulomb limit's normal force as weights (exact: 0 x and x + 0 change nothing)
  const double w_abs = c.coulomb == 1 ? 1.0 : 0.0, w_net = c.coulomb == 0 ? 1.0 : 0.0;
  const double w_elastic = c.coulomb == 2 ? 1.0 : 0.0;
#pragma GCC ivdep
  for (int k = 0; k < n; k++) {
    const double r = sqrt(b.rsq[k]);
    const double rinv = 1.0 / r;
    const double nx = b.dx[k] * rinv, ny = b.dy[k] * rinv, nz = b.dz[k] * rinv;    // from j to i
    const double ri = b.ri[k], rj = b.rj[k];
    const double radsum = ri + rj;
    const double delta = radsum - r;
    const double reff = ri * rj / radsum;
    const double meff = b.mi[k] * b.mj[k] / (b.mi[k] + b.mj[k]);
    // memo eqs. 14-16 at this overlap, one square root for both springs and one for both
    // dashpots: kn d^1/2 = 4/3 E sqrt(R d), gamma_n d^1/4 = alpha sqrt(m kn d^1/2), gamma_t
    // from gamma_n by sqrt(kt / kn)
    const double root = sqrt(reff * delta);
    const double kns = 4.0 / 3.0 * b.e[k] * root;
    const double kts = 8.0 * b.g[k] * root;
    const double gnq = b.alpha[k] * sqrt(meff * kns);
    const double gtq = gnq * b.shear[k];

    // relative velocity of i's surface against j's at the contact point (memo eqs. 3-5)
    const double vi = ri - shift * delta, vj = rj - shift * delta;
    const double wx = vi * b.wix[k] + vj * b.wjx[k];
    const double wy = vi * b.wiy[k] + vj * b.wjy[k];
    const double wz = vi * b.wiz[k] + vj * b.wjz[k];
    const double vrx = b.dvx[k] - (wy * nz - wz * ny);
    const double vry = b.dvy[k] - (wz * nx - wx * nz);
    const double vrz = b.dvz[k] - (wx * ny - wy * nx);
    const double vn = vrx * nx + vry * ny + vrz * nz;    // > 0: separating
    const double vtx = vrx - vn * nx, vty = vry - vn * ny, vtz = vrz - vn * nz;

    // normal: Hertz + Tsuji damping (delta' = -vn), minus moisture (memo eqs. 9-10)
    const double fm = b.fm[k];
    const double fn = kns * delta - gnq * vn - fm;

    // the stored overlap, turned with the contact plane and the mean spin (memo eq. 2)
    const bool was = b.touched[k] > 0.0;
    double x0 = was ? b.xi0[k] : 0.0, x1 = was ? b.xi1[k] : 0.0, x2 = was ? b.xi2[k] : 0.0;
    if constexpr (turn) {
      const double len2 = x0 * x0 + x1 * x1 + x2 * x2;
      const double spin = spin_on * 0.5 * ((b.wix[k] + b.wjx[k]) * nx + (b.wiy[k] + b.wjy[k]) * ny +
                                           (b.wiz[k] + b.wjz[k]) * nz) * dt;
      double px = x0 + spin * (ny * x2 - nz * x1);
      double py = x1 + spin * (nz * x0 - nx * x2);
      double pz = x2 + spin * (nx * x1 - ny * x0);
      const double along = px * nx + py * ny + pz * nz;
      px -= along * nx, py -= along * ny, pz -= along * nz;
      const double plen2 = px * px + py * py + pz * pz;
      const double keep = plen2 > 0.0 ? sqrt(len2 / (plen2 > 0.0 ? plen2 : 1.0)) : 0.0;
      const bool some = len2 > 0.0;
      x0 = some ? px * keep : x0, x1 = some ? py * keep : x1, x2 = some ? pz * keep : x2;
    }

    // memo eq. 11: the Coulomb limit
    const double fcap = w_abs * fabs(fn) + w_net * fn + w_elastic * (fn + fm);
    const double ftmax = fcap > 0.0 ? b.mu[k] * fcap : 0.0;
    const double ftmax2 = ftmax * ftmax;
    double ftx, fty, ftz;
    if constexpr (RULE == MEMO) {
      // trial force of the turned overlap, then stick (increment) or slide (reset to the limit)
      const double tx = -kts * x0 - gtq * vtx, ty = -kts * x1 - gtq * vty, tz = -kts * x2 - gtq * vtz;
      const double tmag2 = tx * tx + ty * ty + tz * tz;
      if constexpr (advance) {
        const bool stick = tmag2 <= ftmax2;
        const double back = -ftmax / (kts * sqrt(stick ? 1.0 : tmag2));
        x0 = stick ? x0 + vtx * dt : back * tx;
        x1 = stick ? x1 + vty * dt : back * ty;
        x2 = stick ? x2 + vtz * dt : back * tz;
      }
      ftx = -kts * x0 - gtq * vtx, fty = -kts * x1 - gtq * vty, ftz = -kts * x2 - gtq * vtz;    // eq. 12
      const double mag2 = ftx * ftx + fty * fty + ftz * ftz;
      const bool over = mag2 > ftmax2;
      const double s = ftmax / sqrt(over ? mag2 : 1.0);
      ftx = over ? ftx * s : ftx, fty = over ? fty * s : fty, ftz = over ? ftz * s : ftz;
    } else {
      // incremental and demp: this step's increment first, then the spring on the in-plane overlap
      if constexpr (advance) x0 += vtx * dt, x1 += vty * dt, x2 += vtz * dt;
      double p0 = x0, p1 = x1, p2 = x2;
      if constexpr (RULE == DEMP) {    // report 9.5.1: S projected onto the current contact plane
        const double along = p0 * nx + p1 * ny + p2 * nz;
        p0 -= along * nx, p1 -= along * ny, p2 -= along * nz;
      }
      ftx = -kts * p0 - gtq * vtx, fty = -kts * p1 - gtq * vty, ftz = -kts * p2 - gtq * vtz;
      const double mag2 = ftx * ftx + fty * fty + ftz * ftz;
      const bool over = mag2 > ftmax2;
      const double s = ftmax / sqrt(over ? mag2 : 1.0);
      ftx = over ? ftx * s : ftx, fty = over ? fty * s : fty, ftz = over ? ftz * s : ftz;
      if constexpr (advance) {    // slid: the spring alone gives F minus the dashpot
        x0 = over ? -(ftx + gtq * vtx) / kts : x0;
        x1 = over ? -(fty + gtq * vty) / kts : x1;
        x2 = over ? -(ftz + gtq * vtz) / kts : x2;
      }
    }
    b.xi0[k] = x0, b.xi1[k] = x1, b.xi2[k] = x2;

    b.fx[k] = fn * nx + ftx, b.fy[k] = fn * ny + fty, b.fz[k] = fn * nz + ftz;
    // torques from the tangential force at the contact point, mid-way in the overlap: -a (n x F_t)
    const double cx = ny * ftz - nz * fty, cy = nz * ftx - nx * ftz, cz = nx * fty - ny * ftx;
    const double ai = ri - 0.5 * delta, aj = rj - 0.5 * delta;
    b.tix[k] = -ai * cx, b.tiy[k] = -ai * cy, b.tiz[k] = -ai * cz;
    b.tjx[k] = -aj * cx, b.tjy[k] = -aj * cy, b.tjz[k] = -aj * cz;
  }
}

template <int RULE, bool ADVANCE> void contact_batch_generic(ContactBatch &b, const ContactRules &c)
{
  contact_batch_body<RULE, ADVANCE>(b, c);
}

template <int RULE, bool ADVANCE>
__attribute__((target("avx2"))) void contact_batch_avx2(ContactBatch &b, const ContactRules &c)
{
  contact_batch_body<RULE, ADVANCE>(b, c);
}

template <int RULE> inline void contact_batch_rule(ContactBatch &b, const ContactRules &c, bool avx2)
{
  if (c.advance)
    avx2 ? contact_batch_avx2<RULE, true>(b, c) : contact_batch_generic<RULE, true>(b, c);
  else
    avx2 ? contact_batch_avx2<RULE, false>(b, c) : contact_batch_generic<RULE, false>(b, c);
}

// the batch under the step's rule, four contacts per instruction where the processor has AVX2
inline void contact_batch(ContactBatch &b, const ContactRules &c, bool avx2)
{
  switch (c.tangential) {
    case MEMO: return contact_batch_rule<MEMO>(b, c, avx2);
    case INCREMENTAL: return contact_batch_rule<INCREMENTAL>(b, c, avx2);
    default: return contact_batch_rule<DEMP>(b, c, avx2);
  }
}

}    // namespace granlab

#endif
