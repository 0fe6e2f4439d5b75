"""Worst-case coil temperature from the thermal network of thesis ch. 2.5.

Three steady heat flows leave a coil dissipating ``P``: through its top
surface to the air (``Q1``), through its bottom surface and the ceramic disc
to the water cooling (``Q2``), and through its inner surface, the ceramic pin
and the disc to the water (``Q3``); fourteen resistances (eqs. 2.107-2.117),
combined into ``R1, R2, R3`` (eqs. 2.118-2.120), give the flows
(eqs. 2.121-2.123), the surface temperatures (eqs. 2.124-2.127) and the
hotspot inside the winding from the 1D conduction solutions
(eqs. 2.135-2.141). The defaults are table 2.2.
"""

from dataclasses import dataclass, fields

from contract.checks import check_bool, check_real

__all__ = ["ThermalNetwork"]


@dataclass(frozen=True)
class ThermalNetwork:
    """Heat-transfer parameters (table 2.2; SI units: W/mK, W/m^2K, m, m^2, C)."""

    k_c: float = 1.0
    k_g: float = 1.0
    k_alox: float = 35.0
    h_c: float = 10.0
    h_wc: float = 1000.0
    t_g: float = 0.2e-3
    c_bw: float = 22.1e-3
    c_bh: float = 11.3e-3
    d_pin: float = 8.8e-3
    d_alox: float = 15.0e-3
    A_t: float = 2167e-6
    A_i: float = 327e-6
    A_bp: float = 67e-6
    T_amb: float = 20.0

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if f.name == "T_amb":
                check_real(v, "Ambient temperature", minimum=-273.15)
            else:
                check_real(v, f"Thermal parameter {f.name}", minimum=0, above=True)

    def resistances(self):
        """The fourteen resistances of eqs. 2.107-2.117 and R1-R3, K/W."""
        s = self
        r = {}
        r["R_ct"] = s.c_bh / (2 * s.k_c * s.A_t)
        r["R_nc"] = 1 / (s.h_c * s.A_t)
        r["R_cb_coil"] = r["R_ct"]
        r["R_gb1"] = s.t_g / (s.k_g * s.A_t)
        r["R_cb_disc"] = s.d_alox / (s.k_alox * s.A_t)
        r["R_gb2"] = r["R_gb1"]
        r["R_wb"] = 1 / (s.h_wc * s.A_t)
        r["R_ci"] = s.c_bw / (2 * s.k_c * s.A_i)
        r["R_gi1"] = s.t_g / (s.k_g * s.A_i)
        r["R_ci1"] = 1 / (s.k_alox * (2 * s.A_i / s.d_pin + 2 * s.A_bp / s.c_bh))
        r["R_gi2"] = s.t_g / (s.k_g * s.A_bp)
        r["R_ci2"] = s.d_alox / (s.k_alox * s.A_bp)
        r["R_gi3"] = r["R_gi2"]
        r["R_wi"] = 1 / (s.h_wc * s.A_bp)
        r["R1"] = r["R_ct"] + r["R_nc"]
        r["R2"] = r["R_cb_coil"] + r["R_gb1"] + r["R_cb_disc"] + r["R_gb2"] + r["R_wb"]
        r["R3"] = (r["R_ci"] + r["R_gi1"] + r["R_ci1"] + r["R_gi2"] + r["R_ci2"] + r["R_gi3"]
                   + r["R_wi"])
        return r

    def solve(self, power, lateral=True):
        """Heat flows (W) and temperatures (C) of a coil dissipating ``power`` (W).

        Parameters
        ----------
        power : float, W
        lateral : bool
            Include the flow ``Q3`` through the inner surface; ``False`` is the
            conservative 1D network of eqs. 2.128-2.129.

        Returns
        -------
        dict
            ``Q1, Q2, Q3, T_ct, T_cb, T_ci, T_co, T_hot_y, T_hot_x, T_hot``.
        """
        check_real(power, "Power", minimum=0)
        check_bool(lateral, "Lateral")
        s, r, P = self, self.resistances(), float(power)
        R1, R2, R3 = r["R1"], r["R2"], r["R3"]
        if lateral:
            Q1 = P * R2 * R3 / (R1 * R3 + R1 * R2 + R2 * R3)
            Q2 = (P - Q1) * R3 / (R2 + R3)
            Q3 = (P - Q1) * R2 / (R2 + R3)
        else:
            # eq. 2.128 as printed reads P R2 / (R1 R2); the parallel split meant is:
            Q1 = P * R2 / (R1 + R2)
            Q2 = P - Q1
            Q3 = 0.0
        T_ct = s.T_amb + Q1 * r["R_nc"]
        T_cb = s.T_amb + Q2 * (R2 - r["R_cb_coil"])
        out = dict(Q1=Q1, Q2=Q2, Q3=Q3, T_ct=T_ct, T_cb=T_cb)
        Py = Q1 + Q2  # heat crossing the winding vertically (text after eq. 2.141)
        if Py > 0:
            out["T_hot_y"] = ((T_ct - T_cb) ** 2 * s.k_c * s.A_t / (2 * Py * s.c_bh)
                              + (T_ct + T_cb) / 2 + Py * s.c_bh / (8 * s.k_c * s.A_t))
        else:
            out["T_hot_y"] = s.T_amb
        if lateral and Q3 > 0:
            T_ci = s.T_amb + Q3 * (R3 - r["R_ci"])
            T_co = T_ci + Q3 * r["R_ci"]
            out.update(T_ci=T_ci, T_co=T_co)
            out["T_hot_x"] = ((T_co - T_ci) ** 2 * s.k_c * s.A_i / (2 * Q3 * s.c_bw)
                              + (T_co + T_ci) / 2)
        else:
            out.update(T_ci=float("nan"), T_co=float("nan"), T_hot_x=float("nan"))
        out["T_hot"] = max(v for v in (out["T_hot_y"], out["T_hot_x"]) if v == v)
        return out
