# The IMAP graph (thesis Fig. 5.4). Modules are added here as they land.
modules:
  qarm: {package: qarm_sim_node, executable: qarm_sim_node, component: "qarm_sim_node.node:component"}
  xarm: {package: xarm_node, executable: xarm_node, component: "xarm_node.node:component"}
  fingm: {package: fingm_node, executable: fingm_node, component: "fingm_node.node:component"}
  gp: {package: gp_node, executable: gp_node, component: "gp_node.node:component"}
  objmod: {package: objmod_node, executable: objmod_node, component: "objmod_node.node:component",
           parameters: {scene: scenes/kitchen.yaml}}
  camera: {package: camera_node, executable: camera_node, component: "camera_node.node:component"}
  imap: {package: imap_node, executable: imap_node, component: "imap_node.node:component"}
