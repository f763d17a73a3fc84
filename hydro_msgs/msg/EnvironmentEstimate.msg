# An estimate of the environment (a plate along the force axis, thesis eq. 5.1: f = k_e (x - x_e), x >= x_e).
std_msgs/Header header

# Estimator that produced it, e.g. "offline_identification", "indirect_adaptive".
string estimator

# Estimated location of the undeformed environment along the force axis, x_e_hat [m].
float64 location

# Estimated stiffness (environment and sensor in series), k_e_hat [N/m].
float64 stiffness

# True once the estimator considers the estimate usable (identification finished, adaptation settled).
bool valid
