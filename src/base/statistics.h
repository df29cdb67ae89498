// General statistics of a sample, shared by every layer above (the noise
// of a campaign, the run-to-run statistics, the consistency checks).
#pragma once

#include <vector>

namespace simucal {

// The middle element of v in sorted order, v[n / 2]: for an even count the
// upper of the two middle values (not their mean). 0 for an empty v.
double Median(std::vector<double> v);

// The element of rank floor(p (n - 1)) of v in sorted order (v reordered),
// p in [0, 1]: p = 0.5 is the lower of the two middle values for an even
// count. 0 for an empty v.
double Quantile(std::vector<double>* v, double p);

// Root mean square of v (0 for an empty v).
double Rms(const std::vector<double>& v);

// Upper-tail probability of a chi-square with k degrees of freedom (k > 0,
// not necessarily whole: the scaled chi-square that matches the first two
// moments of a weighted sum of squares, Satterthwaite).
double ChiSquareUpperTail(double x, double k);

}  // namespace simucal
