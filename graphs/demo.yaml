# The kit's demo module alone (make demo, kit tests).
modules:
  demo: {package: genom, executable: genom_demo, component: "genom.demo:component"}
