/* granlab: a rigid body with mass that moves vertically (lid, LWD plate,
   DCP surcharge and cone-rod), driven by gravity, an applied load (or a
   falling hammer on its anvil) and its Hill-law contacts with the particles
   (report Appendix D, DESIGN 2).

   Why a plugin fix and not fix rigid or a moving granular wall:
   - LAMMPS granular walls have infinite mass and follow prescribed paths
     only; a load- and contact-driven wall is not there.
   - a rigid body of atoms under fix rigid gives a bumpy surface, not the
     report's exact flat disc, and its contact mass would be the body mass.
   This fix keeps the exact analytic shape (a solid disc: flat faces and rim;
   or the DCP cone-rod: rod, cone and tip sphere, report 4.3.3),
   the memo's contact kinematics and sliding rule, its own per-atom
   tangential history (migrates with atoms, written to restart files) and the
   body state (position, velocity) in the restart file. */

#ifndef GRANLAB_FIX_BODY_H
#define GRANLAB_FIX_BODY_H

#include "fix.h"

#include <vector>

namespace LAMMPS_NS {

class FixGranlabBody : public Fix {
 public:
  FixGranlabBody(class LAMMPS *, int, char **);
  ~FixGranlabBody() override;
  int setmask() override;
  void init() override;
  void setup(int) override;
  void initial_integrate(int) override;
  void post_force(int) override;
  void final_integrate() override;
  double compute_vector(int) override;
  int modify_param(int, char **) override;

  void write_restart(FILE *) override;
  void restart(char *) override;
  void grow_arrays(int) override;
  void copy_arrays(int, int, int) override;
  void set_arrays(int) override;
  int pack_exchange(int, double *) override;
  int unpack_exchange(int, double *) override;
  int pack_restart(int, double *) override;
  void unpack_restart(int, int) override;
  int size_restart(int) override;
  int maxsize_restart() override;
  double memory_usage() override;
  // local atom i touched the body (or holds a bridge to it) at the last step
  bool touches(int i) const { return hist && hist[i][3] > 0.0; }

 private:
  static constexpr int NHIST = 4;    // xi_x, xi_y, xi_z, in-contact flag

  enum Shape { DISC, CONE, PLANE, CYLINDER };
  // disc: solid disc of radius rdisc and thickness thick, bottom face at z.
  // cone: rod of radius rrod above a cone of half-angle theta and the same
  // base radius, blunted by a tip sphere of radius rtip tangent to the cone;
  // z is the lowest point of the tip. Both have a vertical axis at (ax, ay).
  int shape;
  double rdisc, thick;
  double rrod, theta, rtip;
  double rcyl;                       // cylinder: the container's inner radius
  double ax, ay;
  double mass, gravity;
  double zbody, vzbody;              // tracked height, vertical velocity
  double eeff, geff, alpha, mu;      // body-particle contact (DESIGN 2)
  int tangential;                    // granlab_tangential.h: memo (default), incremental, demp
  double arm_shift;                  // lever arm r - arm_shift delta: 0.5 (memo eq. 1), 0 (fix wall/gran; no spin turn)
  int coulomb_absolute;              // 0: mu max(Fn, 0) (memo eq. 11); 1: mu |Fn| (fix wall/gran)
  int moist;                         // 'moisture pair': the particles' moisture term on the body's contacts
  class PairGranlabHill *hill;       // ... as pair granlab/hill has it (found at init)
  int fixed;                         // 1 = held in place (reaction measured)
  char *load_var;
  int load_ivar;

  double **hist;                     // per-atom tangential history
  double fbody[3];                   // summed contact force on the body
  double fload;                      // applied downward load (N)
  double ncontact, maxoverlap, maxfraction;
  double local[6];                   // this rank's sums (force, contacts) and maxima of the step
  bool reduced;                      // fbody .. maxfraction hold the step's totals
  void reduce();
  double guard;                      // stop when overlap/radius exceeds this (0 = off)
  double floor;                      // stop when z falls below this (has_floor)
  int has_floor;
  double work;                       // work done on the body by the load (J)
  double load_start;                 // the load at the start of the step (its mean over the step does the work)
  double dt;

  // falling hammer on the anvil (report Appendix B): a second vertical mass
  // in Hertz contact with the body; gap = hammer face - anvil top
  int hammer_on;
  double hmass, hkn, halpha, hgap, hvz;

  // the particles that can reach the body before the next list build (the others are beyond
  // reach + 2 skins of it): rebuilt at each neighbour-list build, when the atoms changed, or when
  // the body has moved half a skin since
  std::vector<int> near;
  bigint near_built;                 // the neighbour build it follows (-1: none yet)
  int near_nlocal;
  double near_z;
  bool every_particle;               // near no: every particle at every step
  void find_near();

  double surface(const double *x, double *nout, double &rbody) const;
  double disc_surface(const double *p, double rho, double *nout) const;
  double cone_surface(const double *p, double rho, double *nout, double &rbody) const;
  int out_of_reach(const double *x, double r) const;
  bool wall() const { return shape == PLANE || shape == CYLINDER; }
  double hammer_force() const;
  void contact_forces();
  void attract(int i, const double *nout, double fm, double *fsum) const;
  double total_vertical_force() const;
};

}    // namespace LAMMPS_NS

#endif
