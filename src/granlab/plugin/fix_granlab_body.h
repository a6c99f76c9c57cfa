/* granlab: a rigid body with mass that moves vertically (lid, LWD plate,
   later the DCP surcharge and cone-rod), driven by gravity, an applied load
   and its Hill-law contacts with the particles (report Appendix D, DESIGN 2).

   Why a plugin fix and not fix rigid or a moving granular wall:
   - LAMMPS granular walls have infinite mass and follow prescribed paths
     only (lammps issue 5087); a load- and contact-driven wall is not there.
   - a rigid body of atoms under fix rigid gives a bumpy surface, not the
     report's exact flat disc, and its contact mass would be the body mass.
   This fix keeps the exact analytic shape (a solid disc: flat faces and rim),
   the memo's contact kinematics and sliding rule, its own per-atom
   tangential history (migrates with atoms, written to restart files) and the
   body state (position, velocity) in the restart file. */

#ifndef GRANLAB_FIX_BODY_H
#define GRANLAB_FIX_BODY_H

#include "fix.h"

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

 private:
  static constexpr int NHIST = 4;    // xi_x, xi_y, xi_z, in-contact flag

  // shape: solid disc of radius rdisc and thickness thick, axis x=y=0,
  // bottom face at z (the body's tracked position)
  double rdisc, thick;
  double mass, gravity;
  double zbody, vzbody;              // bottom-face height, vertical velocity
  double eeff, geff, alpha, mu;      // body-particle contact (DESIGN 2)
  int fixed;                         // 1 = held in place (reaction measured)
  char *load_var;
  int load_ivar;

  double **hist;                     // per-atom tangential history
  double fbody[3];                   // summed contact force on the body
  double fload;                      // applied downward load (N)
  double ncontact, maxoverlap;
  double dt;

  double closest_point(const double *x, double *c) const;
  void contact_forces();
  double total_vertical_force() const;
};

}    // namespace LAMMPS_NS

#endif
