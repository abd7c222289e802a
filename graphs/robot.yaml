# The simulated robot alone: qarm, xarm, fingm (tests of issue 3, manual driving).
modules:
  qarm: {package: qarm_sim_node, executable: qarm_sim_node, component: "qarm_sim_node.node:component",
         parameters: {time_scale: 1.0}}
