"""The studies of the report, in the order of its sections: the one list both
scripts/figures.py and scripts/report.py iterate over.

Each study module has
  figures(F, plt, results)  draws its figures into RESULTS/figures/ through the
                            manifest F (qbplot.Figures); plt is matplotlib.pyplot;
  section(R, results)       appends its REPORT.md section to R (qbplot.Report);
and may have
  headlines(results)        its lines for the report's first screen ("Findings").
A missing input is skipped and said, never an error.
"""

import qbhysteresis
import qbheading
import qbinconsistencies
import qbintegrators
import qblyapunov
import qbmixer
import qbrate
import qbperf
import qbscenarios
import qbstiffness
import qbsweeps

STUDIES = [qbscenarios, qbintegrators, qblyapunov, qbsweeps, qbhysteresis, qbperf, qbheading, qbmixer, qbstiffness, qbrate,
           qbinconsistencies]
