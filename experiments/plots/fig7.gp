# Fig. 7: convergence of every scheme (mean over seeds, 95% CI band) with the
# Oracle's genie utility as a horizontal reference line.
#   gnuplot -e "dir='results/fig7'; out='results/fig7.png'; genie=1.6e7; title='...'" fig7.gp
# reads dir/curves_mean_sum_energy_j.csv, dir/curves_mean_sum_utility.csv
# (episode, then <scheme>_mean, _ci95, _n per scheme) and dir/schemes.txt.
set terminal pngcairo size 1000,460 enhanced font "DejaVu Sans,11"
set output out
set datafile separator ','
set grid
set key noenhanced
labels = dir.'/schemes.txt'
ns = int(system("wc -l < '".labels."'"))
label(i) = system(sprintf("sed -n %dp '%s'", i, labels))
set multiplot layout 1,2 title title noenhanced
set xlabel 'episode'
set key top right
set ylabel 'mean sum energy per step (J)'
set yrange [0:*]
f = dir.'/curves_mean_sum_energy_j.csv'
plot for [i=1:ns] f every ::1 using 1:(column(3*i-1)-column(3*i)):(column(3*i-1)+column(3*i)) \
       with filledcurves fs transparent solid 0.2 noborder lc i notitle, \
     for [i=1:ns] f every ::1 using 1:(column(3*i-1)) with lines lw 2 lc i title label(i)
set key bottom right
set ylabel 'mean sum utility (bit/J)'
set yrange [0:1.5*genie]   # the bands of a few seeds are wide; keep the lines readable
f = dir.'/curves_mean_sum_utility.csv'
plot for [i=1:ns] f every ::1 using 1:(column(3*i-1)-column(3*i)):(column(3*i-1)+column(3*i)) \
       with filledcurves fs transparent solid 0.2 noborder lc i notitle, \
     for [i=1:ns] f every ::1 using 1:(column(3*i-1)) with lines lw 2 lc i title label(i), \
     genie with lines dt 2 lw 2 lc rgb 'black' title 'Oracle genie value (airs_oracle)'
unset multiplot
