# The offline study: the paper's scenario (model.md §1–§7) for each controller, and the
# departures used to check the paper's claims. Every run starts from c(ν,0) = 0.5 ν²,
# ξ_d = π/4, the dead-zone of §2 and the faults of (40), unless its entry says otherwise.
# Keys of a run: label, controller, gains (overrides of gains.yaml), injector (a
# make_injector config; {} = the paper's), plant (PlantConfig overrides), departure (text:
# how it departs from the paper; absent = the paper's setting).
duration: 10.0
xi_d: 0.7853981633974483
runs:
  - {label: diftc, controller: diftc}
  - {label: pdc, controller: pdc}
  - {label: bc, controller: bc}
  - {label: ftc, controller: ftc}
  # the paper's continuous setting: the controller evaluated at every FD step (Δt = 3.75e-5)
  - label: diftc_fd_rate
    controller: diftc
    plant: {integrator: fd, period: 3.75e-5}
departures:
  - label: diftc_delta_0.5
    controller: diftc
    gains: {delta: 0.5}
    departure: "δ = 0.5 instead of 0.05 (U_b = 0 then gives ξ_e decay with η/δ = 2 s)"
  - label: diftc_omega_initial
    controller: diftc
    gains: {omega_leak: initial}
    departure: "ω̂ law leaking toward ω̂(0) (Lemma 1 form) instead of toward 0"
  - label: diftc_gamma_sigma_5
    controller: diftc
    gains: {Gamma_sigma: 5.0}
    departure: "Γ_σ = 5·I₄ instead of 0.1·I₄"
  - label: diftc_rho_h_1000
    controller: diftc
    gains: {rho_h: 1000.0}
    departure: "ρ_h = 1000 instead of 50 (a sharper inverse)"
  - label: diftc_no_faults
    controller: diftc
    injector: {deadzone: {enabled: false}, faults: {enabled: false}}
    departure: "dead-zone and faults switched off"
  - label: diftc_stuck
    controller: diftc
    injector: {faults: {kind: stuck, stuck: {t_s: [2.0], t_e: [4.0]}}}
    departure: "stuck actuator on [2, 4) s instead of (40) (Remark 7)"
