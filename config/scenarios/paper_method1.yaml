# The paper's scenario, method 1 (Yao et al. 2019): virtual target (7), improved ILOS (8),
# BASMC (10)-(12). The defaults of config/ are this scenario; this file names the run.
/**/runner:
  ros__parameters:
    name: method1
