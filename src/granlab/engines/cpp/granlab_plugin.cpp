/* granlab plugin entry point. The wheel ships no lammpsplugin.h, so the
   documented plugin struct (LAMMPS Developer guide, "Writing plugins") is
   declared here. GRANLAB_LAMMPS_VERSION is passed by granlab's build. */

#include "compute_granlab_bed.h"
#include "fix_granlab_body.h"
#include "fix_granlab_guard.h"
#include "fix_granlab_hill_history.h"
#include "pair_granlab_hill.h"

using namespace LAMMPS_NS;

extern "C" {
typedef void *(lammpsplugin_factory1)(void *);
typedef void *(lammpsplugin_factory2)(void *, int, char **);
typedef struct {
  const char *version;
  const char *style;
  const char *name;
  const char *info;
  const char *author;
  union {
    lammpsplugin_factory1 *v1;
    lammpsplugin_factory2 *v2;
  } creator;
  void *handle;
} lammpsplugin_t;
typedef void (*lammpsplugin_regfunc)(lammpsplugin_t *, void *);
void lammpsplugin_init(void *, void *, void *);
}

static Fix *body_creator(LAMMPS *lmp, int argc, char **argv)
{
  return new FixGranlabBody(lmp, argc, argv);
}

static Fix *guard_creator(LAMMPS *lmp, int argc, char **argv)
{
  return new FixGranlabGuard(lmp, argc, argv);
}

static Fix *hill_history_creator(LAMMPS *lmp, int argc, char **argv)
{
  return new FixGranlabHillHistory(lmp, argc, argv);
}

static Compute *bed_creator(LAMMPS *lmp, int argc, char **argv)
{
  return new ComputeGranlabBed(lmp, argc, argv);
}

static Pair *hill_creator(LAMMPS *lmp)
{
  return new PairGranlabHill(lmp);
}

static lammpsplugin_t describe(void *handle, const char *style, const char *name, const char *info)
{
  lammpsplugin_t plugin;
  plugin.version = GRANLAB_LAMMPS_VERSION;
  plugin.style = style;
  plugin.name = name;
  plugin.info = info;
  plugin.author = "granlab developers";
  plugin.handle = handle;
  return plugin;
}

static void register_style(void *lmp, void *handle, void *regfunc, const char *style, const char *name,
                           const char *info, lammpsplugin_factory2 *creator)
{
  lammpsplugin_t plugin = describe(handle, style, name, info);
  plugin.creator.v2 = creator;
  (*(lammpsplugin_regfunc) regfunc)(&plugin, lmp);
}

extern "C" void lammpsplugin_init(void *lmp, void *handle, void *regfunc)
{
  register_style(lmp, handle, regfunc, "fix", "granlab/body",
               "granlab rigid body with mass moving vertically (lid, plate, surcharge, cone-rod)",
               (lammpsplugin_factory2 *) &body_creator);
  register_style(lmp, handle, regfunc, "fix", "granlab/guard", "granlab particle overlap guard",
               (lammpsplugin_factory2 *) &guard_creator);
  register_style(lmp, handle, regfunc, "fix", "granlab/hill/history", "contact history of pair granlab/hill",
               (lammpsplugin_factory2 *) &hill_history_creator);
  register_style(lmp, handle, regfunc, "compute", "granlab/bed",
                 "granlab's bed monitors in one pass (mean height and speed, resting particles, surface)",
                 (lammpsplugin_factory2 *) &bed_creator);
  lammpsplugin_t pair = describe(handle, "pair", "granlab/hill",
                                 "granlab's contact law: Hertz-Mindlin, Tsuji damping, moisture (report Appendix D)");
  pair.creator.v1 = (lammpsplugin_factory1 *) &hill_creator;
  (*(lammpsplugin_regfunc) regfunc)(&pair, lmp);
}
