"""The command filter of command-filtered backstepping (Farrell, Polycarpou, Sharma, Dong,
"Command filtered backstepping", IEEE Trans. Automatic Control 54(6):1391-1395, 2009,
Fig. 1): a second-order low-pass with magnitude and rate limits,

    x1' = x2
    x2' = 2 zeta omega (S_R(omega / (2 zeta) (S_M(x0) - x1)) - x2)

x_c = x1 is the filtered command, x_c' = x2 its exact derivative (no differentiator);
S_M clips the raw command x0 to [lower, upper], S_R the rate to [rate_lower, rate_upper].
Without the limits it is omega^2 / (s^2 + 2 zeta omega s + omega^2).

Explicit Euler in the protocol order: each instant (command_filter_step) first advances
the state by dt with the rates of the previous instant, then returns (x_c, x_c') and the
next rates from this instant's x0 and limits. The linear part is stable and does not
oscillate in discrete time for omega dt < 1 (zeta = 1: the Euler map's double
eigenvalue 1 - omega dt).
"""


def clip(value, lower, upper):
    """value limited to [lower, upper]."""
    return lower if value < lower else (upper if value > upper else value)


def command_filter_step(x, rate, started, x0, dt, lower, upper, rate_lower, rate_upper,
                        frequency, damping, start):
    """One instant of the filter, floats and pairs in and out (a compiled loop can run
    this source): the state x = (x1, x2) advanced by dt with the previous instant's
    `rate` (on the first instant, started false, the state is (clip(start), 0)), then the
    rates of this instant's raw command x0 and limits. Returns (x1, x2, x1', x2'): the
    filtered command x_c = x1, its derivative x2 and the rates for the next instant."""
    if started:
        x1, x2 = x[0] + dt * rate[0], x[1] + dt * rate[1]
    else:
        x1, x2 = clip(start, lower, upper), 0.0
    w, z = frequency, damping
    wanted = clip(0.5 * w / z * (clip(x0, lower, upper) - x1), rate_lower, rate_upper)
    return x1, x2, x2, 2.0 * z * w * (wanted - x2)
