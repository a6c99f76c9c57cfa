/* granlab: the tangential force of a Hill contact under three rules, shared by pair
   granlab/hill and fix granlab/body (docs/contact-law.md writes out the equations).

   memo         report Appendix D eqs. 11-12 as written (the report's PFC3D model): the stick
                test on the trial force of last step's rotated overlap, without this step's
                increment; on sliding the overlap is reset to the limit along -F*.
   incremental  displacement-based, as LAMMPS's 'tangential mindlin': xi <- rotated xi + v_t dt,
                F* = -k xi - g v_t; past the limit F = F_max F* / |F*| and xi is set back so that
                the spring alone gives F minus the dashpot (Coulomb-consistent).
   demp         report 9.5.1's DEMP-3D: the increments summed without rotation (S <- S + v_t dt),
                the spring acting on S projected onto the current contact plane; past the limit
                as incremental, S set back in the plane.

   xi on entry: the stored overlap made ready for this step (memo, incremental: turned into the
   contact plane, eq. 2; demp: S as stored); on exit the value to store. A run's setup
   (advance false) takes the stored overlap as it is: the force the last step ended with. */

#ifndef GRANLAB_TANGENTIAL_H
#define GRANLAB_TANGENTIAL_H

#include <cmath>
#include <cstring>

namespace granlab {

enum TangentialRule { MEMO = 0, INCREMENTAL = 1, DEMP = 2 };

// the rule named by a deck keyword, -1 when unknown
inline int tangential_rule(const char *name)
{
  if (strcmp(name, "memo") == 0) return MEMO;
  if (strcmp(name, "incremental") == 0) return INCREMENTAL;
  if (strcmp(name, "demp") == 0) return DEMP;
  return -1;
}

// whether a rule turns the stored overlap with the contact plane before the step (eq. 2)
inline bool rotates(int rule)
{
  return rule != DEMP;
}

// F = F_max f/|f| when |f| > F_max (memo eq. 12; magnitudes compared squared: a sticking
// contact needs no square root); true when it capped
inline bool cap(double *ft, double ftmax)
{
  const double mag2 = ft[0] * ft[0] + ft[1] * ft[1] + ft[2] * ft[2];
  if (mag2 <= ftmax * ftmax) return false;
  const double s = ftmax / sqrt(mag2);
  ft[0] *= s, ft[1] *= s, ft[2] *= s;
  return true;
}

// tangential force ft of a contact with spring ks = k_t d^1/2, dashpot gs = gamma_t d^1/4,
// tangential velocity vt (the relative velocity of i's surface against j's), limit ftmax
inline void tangential_force(int rule, double *xi, const double *n, const double *vt, double ks, double gs,
                             double ftmax, double dt, bool advance, double *ft)
{
  if (rule == MEMO) {
    // memo eq. 11: trial force of the rotated overlap, then stick (increment) or slide (reset)
    double trial[3];
    for (int k = 0; k < 3; k++) trial[k] = -ks * xi[k] - gs * vt[k];
    const double tmag2 = trial[0] * trial[0] + trial[1] * trial[1] + trial[2] * trial[2];
    if (!advance) {
      // setup: the force of the stored overlap, capped below
    } else if (tmag2 <= ftmax * ftmax) {
      for (int k = 0; k < 3; k++) xi[k] += vt[k] * dt;
    } else {
      const double back = -ftmax / (ks * sqrt(tmag2));    // the spring stretched to the limit, against F*
      for (int k = 0; k < 3; k++) xi[k] = back * trial[k];
    }
    for (int k = 0; k < 3; k++) ft[k] = -ks * xi[k] - gs * vt[k];    // memo eq. 12
    cap(ft, ftmax);
    return;
  }
  // incremental and demp: this step's increment first, then the spring on the in-plane overlap
  if (advance)
    for (int k = 0; k < 3; k++) xi[k] += vt[k] * dt;
  double p[3] = {xi[0], xi[1], xi[2]};
  if (rule == DEMP) {    // report 9.5.1: S projected onto the current contact plane
    const double along = p[0] * n[0] + p[1] * n[1] + p[2] * n[2];
    for (int k = 0; k < 3; k++) p[k] -= along * n[k];
  }
  for (int k = 0; k < 3; k++) ft[k] = -ks * p[k] - gs * vt[k];
  if (cap(ft, ftmax) && advance)    // slid: the spring alone gives F minus the dashpot
    for (int k = 0; k < 3; k++) xi[k] = -(ft[k] + gs * vt[k]) / ks;
}

}    // namespace granlab

#endif
