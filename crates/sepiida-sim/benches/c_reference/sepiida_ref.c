/*
 * Scalar C reference of the Sepiida planar model, for the speed comparison of issue 10.
 *
 * The same model as `sepiida-model` (docs/model.md §2-§4): all 8 states (x, z, theta, p1,
 * p3, pi2, r_m, V_b), the closed-form velocities from the momenta, the hydrodynamic loads
 * with the envelope rule (alpha held at +-alpha_max, drag clamped at 0), the rate-limited
 * first-order servos of the movable mass and the bladder, classical RK4 with a fixed step,
 * and the run loop of `sepiida simulate`: the Fig. 15 PWM staircase (PWM 5 -> 17 -> 5, 20 s
 * per count, then the last count held), a sample every 0.1 s, the pitch range and the time
 * outside the envelope / with the drag clamped counted per step.
 *
 * It is written as a careful C programmer would write it for speed, without changing the
 * arithmetic: the envelope flags of a step come from the first stage of the next step
 * (f at the step's end), time is t0 + n*dt, and the derivative is evaluated 4 times a step.
 * With the same expressions in the same order (and no FMA contraction: plain x86-64 has no
 * FMA without -march), it reproduces the Rust results bit for bit: `check.sh` compares the
 * final state.
 *
 * Build (bench only, never by `cargo test`): gcc -O3 -o sepiida_ref sepiida_ref.c -lm
 * Run:   sepiida_ref DURATION_S [CSV_PATH]
 *   without CSV_PATH only the summary is printed; with it the 19 columns of
 *   `sepiida simulate`'s timeseries.csv are written, each number with "%.17g" (the C
 *   library's round-trip format; C has no shortest round-trip formatter).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

/* The paper vehicle, vehicles/sepiida.toml, in SI units (the same conversions as Rust). */
static const double CM = 0.01, CM3 = 1e-6;
static double mass_total, j_hull, m_f1, m_f3, j_f2;
static double mbar, stroke, pwm_max, r_p3, v_max, tau_m;
static double cap, neutral, q_max, tau_b, x_b;
static double k_d0, k_d, k_l0, k_alpha, k_m0, k_m, k_q, k_om1, k_om2, alpha_max, v_min;
static double rho, g;
/* Derived constants (Plant::new). */
static double m1_total, m3_total, j2;

static void vehicle(void) {
    mass_total = 10.85; j_hull = 0.60;
    m_f1 = 0.7739; m_f3 = 20.3778; j_f2 = 14.2225;
    mbar = 2.09; stroke = 10.16 * CM; pwm_max = 22.0; r_p3 = 2.32 * CM;
    v_max = 1.0 * CM; tau_m = 0.2;
    cap = 1000.0 * CM3; neutral = 500.0 * CM3; q_max = 10.0 * CM3; tau_b = 2.0; x_b = 0.0 * CM;
    k_d0 = 4.4214; k_d = -3.7514; k_l0 = -0.3123; k_alpha = 107.891;
    k_m0 = 0.1859; k_m = -42.4821; k_q = -108.02; k_om1 = -1.6; k_om2 = 0.0;
    alpha_max = 25.0 * (M_PI / 180.0); v_min = 0.01;
    rho = 1000.0; g = 9.81;
    /* No offset mass in the paper vehicle: m_w = 0. */
    double m_h = mass_total - mbar - 0.0;
    double m_rigid = m_h + mbar + 0.0;
    m1_total = m_rigid + m_f1;
    m3_total = m_rigid + m_f3;
    j2 = j_hull + j_f2 + 0.0 * (0.0 * 0.0 + 0.0 * 0.0);
}

static double clamp(double x, double lo, double hi) { return x < lo ? lo : (x > hi ? hi : x); }

typedef struct { double mass_cmd, bladder_cmd; } commands;

typedef struct {
    double v1, v3, q, alpha, m0, z_dot;
    int outside, clamped;
} obs;

/* The right-hand side (Plant::evaluate). */
static void evaluate(const commands *c, const double y[8], double dy[8], obs *o) {
    double theta = y[2];
    double sin_t = sin(theta), cos_t = cos(theta);
    double mass_rate = clamp((c->mass_cmd - y[6]) / tau_m, -v_max, v_max);
    double bladder_rate = clamp((c->bladder_cmd - y[7]) / tau_b, -q_max, q_max);
    /* Velocities from the momenta (closed form, (1,2) entry of M is zero). */
    double r1 = y[6] - 0.5 * stroke, r3 = r_p3;
    double a = m1_total, b = m3_total;
    double cc = mbar * r3 + 0.0 * 0.0;
    double d = -(mbar * r1 + 0.0 * 0.0);
    double e = j2 + mbar * (r1 * r1 + r3 * r3);
    double h1 = y[3] - mbar * mass_rate;
    double h3 = y[4];
    double h2 = y[5] - mbar * r3 * mass_rate;
    double q = (h2 - cc * h1 / a - d * h3 / b) / (e - cc * cc / a - d * d / b);
    double v1 = (h1 - cc * q) / a, v3 = (h3 - d * q) / b;

    double m0 = rho * (neutral - y[7]) + 0.0;
    /* Hydrodynamic loads (HydroCoefficients::loads). */
    double v_sq = v1 * v1 + v3 * v3;
    double damping = k_om1 * q + k_om2 * q * fabs(q);
    double fx = 0.0, fz = 0.0, moment, alpha = 0.0;
    int outside = 0, clamped = 0;
    if (v_sq == 0.0) {
        moment = damping;
    } else {
        double speed = sqrt(v_sq);
        alpha = atan2(v3, v1);
        double sin_a = v3 / speed, cos_a = v1 / speed;
        double alpha_fit = clamp(alpha, -alpha_max, alpha_max);
        double drag_poly = k_d0 + k_d * alpha * alpha;
        double drag = fmax(drag_poly, 0.0) * v_sq;
        double lift = (k_l0 + k_alpha * alpha_fit) * v_sq;
        moment = (k_m0 + k_m * alpha_fit) * v_sq + k_q * q * v_sq + damping;
        fx = -drag * cos_a + lift * sin_a;
        fz = -drag * sin_a - lift * cos_a;
        outside = alpha != alpha_fit && speed >= v_min;
        clamped = drag_poly < 0.0 && speed >= v_min;
    }
    double f1 = -m0 * g * sin_t + fx;
    double f3 = m0 * g * cos_t + fz;
    double delta_v = y[7] - neutral;
    double torque = -mbar * g * (r1 * cos_t + r3 * sin_t) - 0.0 * g * (0.0 * cos_t + 0.0 * sin_t) +
                    x_b * rho * g * delta_v * cos_t + moment;
    double p1 = y[3], p3 = y[4];
    double x_dot = v1 * cos_t + v3 * sin_t;
    double z_dot = -v1 * sin_t + v3 * cos_t;
    dy[0] = x_dot; dy[1] = z_dot; dy[2] = q;
    dy[3] = -p3 * q + f1; dy[4] = p1 * q + f3; dy[5] = p3 * v1 - p1 * v3 + torque;
    dy[6] = mass_rate; dy[7] = bladder_rate;
    o->v1 = v1; o->v3 = v3; o->q = q; o->alpha = alpha; o->m0 = m0; o->z_dot = z_dot;
    o->outside = outside; o->clamped = clamped;
}

/* One RK4 step from y with the first stage k1 = f(y) already known. */
static void rk4(const commands *c, const double y[8], const double k1[8], double h, double out[8]) {
    double k2[8], k3[8], k4[8], s[8];
    obs o;
    double hh = 0.5 * h;
    for (int i = 0; i < 8; i++) s[i] = y[i] + hh * k1[i];
    evaluate(c, s, k2, &o);
    for (int i = 0; i < 8; i++) s[i] = y[i] + hh * k2[i];
    evaluate(c, s, k3, &o);
    for (int i = 0; i < 8; i++) s[i] = y[i] + h * k3[i];
    evaluate(c, s, k4, &o);
    double h6 = h / 6.0;
    for (int i = 0; i < 8; i++) out[i] = y[i] + h6 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
}

static FILE *csv;

static void sample(const commands *c, double t, const double y[8], const obs *o) {
    if (!csv) return;
    const double DEG = 180.0 / M_PI;
    double speed = hypot(o->v1, o->v3);
    double r_rest = atan2(-mbar * (c->mass_cmd - 0.5 * stroke), mbar * r_p3);
    fprintf(csv,
            "%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,"
            "%.17g,%.17g,%.17g,%.17g,%.17g\n",
            t, y[0], y[1], y[2] * DEG, o->q * DEG, y[6] * 100.0, c->mass_cmd * 100.0,
            c->mass_cmd / stroke * pwm_max, (y[6] - 0.5 * stroke) * 100.0, y[7] * 1e6,
            c->bladder_cmd * 1e6, o->m0, o->v1, o->v3, speed, o->alpha * DEG,
            (y[2] - o->alpha) * DEG, 0.0 - o->z_dot, r_rest * DEG);
}

int main(int argc, char **argv) {
    if (argc < 2) {
        fprintf(stderr, "usage: %s DURATION_S [CSV_PATH]\n", argv[0]);
        return 2;
    }
    double duration = atof(argv[1]);
    if (!(duration > 480.0)) {
        fprintf(stderr, "DURATION_S must exceed the staircase's last change at 480 s\n");
        return 2;
    }
    if (argc > 2) {
        csv = fopen(argv[2], "w");
        if (!csv) { perror(argv[2]); return 1; }
        fputs("time_s,x_m,depth_m,pitch_deg,pitch_rate_deg_s,r_m_cm,r_m_command_cm,"
              "pwm_command_counts,r_p1_cm,bladder_cm3,bladder_command_cm3,net_heaviness_kg,"
              "v1_m_s,v3_m_s,speed_m_s,angle_of_attack_deg,glide_path_deg,vertical_speed_m_s,"
              "rest_pitch_of_command_deg\n", csv);
    }
    vehicle();
    const double dt = 0.01, interval = 0.1, dwell = 20.0;
    /* The staircase PWM 5..17..5: 25 counts. */
    double pwm[25];
    for (int k = 0; k < 13; k++) pwm[k] = 5.0 + k;
    for (int k = 13; k < 25; k++) pwm[k] = 17.0 - (k - 12);
    commands c = {pwm[0] / pwm_max * stroke, 500.0 * CM3};
    int next_change = 1;

    double y[8] = {0};
    y[1] = 3.0;
    y[2] = atan2(-mbar * (c.mass_cmd - 0.5 * stroke), mbar * r_p3);
    y[6] = c.mass_cmd;
    y[7] = c.bladder_cmd;

    double k1[8];
    obs o;
    evaluate(&c, y, k1, &o);
    double t = 0.0;
    sample(&c, t, y, &o);
    double pitch_lo = y[2], pitch_hi = y[2], outside = 0.0, clamped = 0.0;
    unsigned long long steps = 0;
    long n_samples = (long)ceil(duration / interval - 1e-9);
    for (long k = 1; k <= n_samples; k++) {
        double t_sample = fmin(k * interval, duration);
        while (t < t_sample) {
            double change = next_change < 25 ? next_change * dwell : INFINITY;
            double seg_end = fmin(change, t_sample);
            double seg_start = t;
            /* Whole steps of dt; a last short step only where the segment is not a whole
             * number of steps. */
            double n_f = (seg_end - seg_start) / dt;
            long n = (long)ceil(n_f - 1e-6);
            int exact = fabs(n_f - n) <= 1e-6;
            for (long j = 1; j <= n; j++) {
                double h = (j < n || exact) ? dt : seg_end - t;
                double y1[8];
                rk4(&c, y, k1, h, y1);
                double t1 = j < n ? seg_start + j * dt : seg_end;
                for (int i = 0; i < 8; i++) y[i] = y1[i];
                /* f at the step's end: the next step's k1, and the step's envelope flags. */
                evaluate(&c, y, k1, &o);
                if (o.outside) outside += t1 - t;
                if (o.clamped) clamped += t1 - t;
                t = t1;
                steps++;
            }
            if (next_change < 25 && t >= change) {
                c.mass_cmd = pwm[next_change] / pwm_max * stroke;
                next_change++;
                evaluate(&c, y, k1, &o); /* new commands: new k1 */
            }
        }
        sample(&c, t, y, &o);
        if (y[2] < pitch_lo) pitch_lo = y[2];
        if (y[2] > pitch_hi) pitch_hi = y[2];
    }
    if (csv && fclose(csv) != 0) { perror("csv"); return 1; }
    printf("steps %llu\nduration %.17g\npitch_range_deg %.17g %.17g\n", steps, t,
           pitch_lo * 180.0 / M_PI, pitch_hi * 180.0 / M_PI);
    printf("outside_s %.17g\nclamped_s %.17g\n", outside, clamped);
    printf("state");
    for (int i = 0; i < 8; i++) printf(" %.17g", y[i]);
    printf("\n");
    return 0;
}
