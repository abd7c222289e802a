# gP alone (tests of the grasp planner's requests).
modules:
  gp: {package: gp_node, executable: gp_node, component: "gp_node.node:component"}
