# Table A.4 of Rengarajan (1991), Appendix 1: "Experimentally evaluated damping
# values for Nissan 300ZX Adjustable Rear Shock Absorber [70]".
# Values transcribed exactly as printed (units: velocity m/s, coefficients N s/m).
#
# The table has two sections, headed "COMPRESSION" and "EXTENSION". Each gives,
# per mode, a break velocity V and two damping coefficients (for V < v_break and
# V > v_break). The coefficient row under "COMPRESSION" is labelled "C_e"
# (normally the EXTENSION coefficient) and the row under "EXTENSION" is labelled
# "C_c" (normally the COMPRESSION coefficient): the printed labels contradict
# the section headings. We therefore store the sections by their HEADINGS
# (compression_section / extension_section) and keep the printed label as a
# string; saq_plant.damper_fit.compare_with_table tests both readings
# ("as printed": heading = stroke; "swapped": sections exchanged) against the
# measured data of Tables A.1-A.3.
#
# Printed oddities: firm COMPRESSION low coefficient printed "2500.00" (two
# decimals, elsewhere one); the break velocities are printed with 2 or 3
# decimals ("< 0.20", "< 0.15", "< 0.16"); soft EXTENSION has the same
# coefficient (1666.0) on both sides of its break, i.e. it is linear.
source: "Rengarajan (1991), Appendix 1, Table A.4"
units: {v_break: m/s, c_low: N s/m, c_high: N s/m}
modes:
  soft:
    compression_section: {printed_label: C_e, v_break: 0.235, c_low: 1250.0, c_high: 1578.0}
    extension_section:   {printed_label: C_c, v_break: 0.15,  c_low: 1666.0, c_high: 1666.0}
  normal:
    compression_section: {printed_label: C_e, v_break: 0.160, c_low: 2400.0, c_high: 1818.0}
    extension_section:   {printed_label: C_c, v_break: 0.180, c_low: 3000.0, c_high: 1428.0}
  firm:
    compression_section: {printed_label: C_e, v_break: 0.20,  c_low: 2500.0, c_high: 1107.0}
    extension_section:   {printed_label: C_c, v_break: 0.16,  c_low: 3000.0, c_high: 1428.0}
