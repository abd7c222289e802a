# The hand-over graph (thesis 2.4, Fig. 2.6): the IMAP graph with a second robot. Robot 1 is the
# instances qarm, xarm, fingm; robot 2 its own instances qarm2, xarm2, fingm2 (the naming scheme:
# robot k > 1 is <module>k; README "Two robots"). Each qarm starts where the scene file puts it
# (robot: robot 1, robots.qarm2: robot 2); gP, ObjMod and IMAP read both robots' states. The human
# receiver (human_node, thesis 3.7.1) stands where the scene's `human` puts it; it takes what it is
# offered on /human/take (or by itself after its take_after parameter, if > 0).
modules:
  qarm: {package: qarm_sim_node, executable: qarm_sim_node, component: "qarm_sim_node.node:component",
         parameters: {scene: scenes/handover.yaml}}
  xarm: {package: xarm_node, executable: xarm_node, component: "xarm_node.node:component"}
  fingm: {package: fingm_node, executable: fingm_node, component: "fingm_node.node:component"}
  qarm2: {package: qarm_sim_node, executable: qarm_sim_node, component: "qarm_sim_node.node:component",
          parameters: {scene: scenes/handover.yaml}}
  xarm2: {package: xarm_node, executable: xarm_node, component: "xarm_node.node:component",
          parameters: {qarm: qarm2}}
  fingm2: {package: fingm_node, executable: fingm_node, component: "fingm_node.node:component",
           parameters: {qarm: qarm2}}
  gp: {package: gp_node, executable: gp_node, component: "gp_node.node:component"}
  objmod: {package: objmod_node, executable: objmod_node, component: "objmod_node.node:component",
           parameters: {scene: scenes/handover.yaml}}
  imap: {package: imap_node, executable: imap_node, component: "imap_node.node:component"}
  human: {package: human_node, executable: human_node, component: "human_node.node:component",
          parameters: {scene: scenes/handover.yaml}}
