"""Physical constants and the paper's fixed parameters, each with unit and source."""

MU_EARTH_M3_S2 = 3.986004418e14  # geocentric gravitational constant [m^3/s^2], IERS/WGS-84
WGS84_A_M = 6378137.0  # WGS-84 equatorial radius a [m]
WGS84_B_M = 6356752.3  # WGS-84 polar radius b [m] (docs/model.md)
RHO_SEA_LEVEL_KG_M3 = 1.225  # sea-level density rho_L [kg/m^3], US76 (paper Sec. II)

# The paper's "practical design conditions" (Sec. II, after Eq. 16).
PAPER_EA_N = 2e4  # tether axial stiffness EA [N]
PAPER_R0_M = 6.5779e6  # reference orbit radius R0 [m] (orbiter at ~200 km)
PAPER_EARTH_RATE_RAD_S = 7.3e-5  # Earth angular velocity Omega [rad/s]
EARTH_ROTATION_RAD_S = 7.292115e-5  # WGS-84 Earth rotation rate [rad/s]: for ground tracks
PAPER_CDS_M2 = 2.0  # drag coefficient times reference area C_D S [m^2]
PAPER_ECCENTRICITY = 1.5e-4  # e of Figs. 2-5 [-]
# the paper's critical length: R = 0 at 61 km for 500 kg (Sec. II, Fig. 3), US76
PAPER_CRITICAL_LENGTH_M = 61e3  # [m]
PAPER_CRITICAL_MASS_KG = 500.0  # [kg]

ORBITS_11 = 70.0  # 11 orbits as the paper counts them: t = 70 (Sec. II) [-]
SIX_ORBITS = 12.0 * 3.141592653589793  # six orbits, the span of Fig. 9: t = 12 pi [-]
