name: holes200
mechanism:
  kind: planar_3rpr
  theta: 1.0
  r: 0.4
  lmin: 0.3
  lmax: 1.3
  jmin: 0.5
  aspect: 1
  phi_range: [0, 90]
workpiece:
  extent: [-0.65, 0.65, -0.65, 0.65]
  size: [256, 256]
  shapes:
  - rect: [-0.1, 0.1, -0.3, 0.3]
clearance: 0.03
grid: {L: 128}
drives: {vmax: 0.05, amax: 0.1}
program:
  order: free
  home:
    pose: [-0.45, 0.0, 45]
  stages:
  - start:
      pose: &id001 [0.2745, 0.3079, 45.6]
    end:
      pose: *id001
    duration: 1.0
  - start:
      pose: &id002 [-0.1928, -0.4461, 40.3]
    end:
      pose: *id002
    duration: 1.0
  - start:
      pose: &id003 [-0.0824, -0.4547, 27.0]
    end:
      pose: *id003
    duration: 1.0
  - start:
      pose: &id004 [0.4493, 0.1524, 34.4]
    end:
      pose: *id004
    duration: 1.0
  - start:
      pose: &id005 [0.3098, -0.1076, 44.7]
    end:
      pose: *id005
    duration: 1.0
  - start:
      pose: &id006 [0.159, -0.4392, 47.2]
    end:
      pose: *id006
    duration: 1.0
  - start:
      pose: &id007 [-0.2057, 0.3797, 27.6]
    end:
      pose: *id007
    duration: 1.0
  - start:
      pose: &id008 [0.1613, 0.3701, 34.1]
    end:
      pose: *id008
    duration: 1.0
  - start:
      pose: &id009 [0.3559, 0.3722, 25.7]
    end:
      pose: *id009
    duration: 1.0
  - start:
      pose: &id010 [0.1867, -0.4988, 45.1]
    end:
      pose: *id010
    duration: 1.0
  - start:
      pose: &id011 [0.2756, -0.1835, 31.0]
    end:
      pose: *id011
    duration: 1.0
  - start:
      pose: &id012 [0.1787, -0.0515, 57.0]
    end:
      pose: *id012
    duration: 1.0
  - start:
      pose: &id013 [-0.238, -0.1802, 57.0]
    end:
      pose: *id013
    duration: 1.0
  - start:
      pose: &id014 [0.3104, -0.1321, 63.0]
    end:
      pose: *id014
    duration: 1.0
  - start:
      pose: &id015 [-0.0905, 0.4364, 47.2]
    end:
      pose: *id015
    duration: 1.0
  - start:
      pose: &id016 [-0.2339, 0.2414, 52.0]
    end:
      pose: *id016
    duration: 1.0
  - start:
      pose: &id017 [0.1658, -0.0362, 33.9]
    end:
      pose: *id017
    duration: 1.0
  - start:
      pose: &id018 [0.1268, -0.3929, 52.7]
    end:
      pose: *id018
    duration: 1.0
  - start:
      pose: &id019 [-0.2754, -0.1095, 56.9]
    end:
      pose: *id019
    duration: 1.0
  - start:
      pose: &id020 [0.278, -0.3471, 53.5]
    end:
      pose: *id020
    duration: 1.0
  - start:
      pose: &id021 [-0.0185, 0.4585, 37.7]
    end:
      pose: *id021
    duration: 1.0
  - start:
      pose: &id022 [-0.0881, -0.4991, 41.8]
    end:
      pose: *id022
    duration: 1.0
  - start:
      pose: &id023 [0.1183, 0.435, 61.9]
    end:
      pose: *id023
    duration: 1.0
  - start:
      pose: &id024 [-0.1554, 0.4889, 32.5]
    end:
      pose: *id024
    duration: 1.0
  - start:
      pose: &id025 [-0.3242, 0.0271, 35.3]
    end:
      pose: *id025
    duration: 1.0
  - start:
      pose: &id026 [0.3279, -0.2213, 42.9]
    end:
      pose: *id026
    duration: 1.0
  - start:
      pose: &id027 [0.3229, -0.1627, 56.7]
    end:
      pose: *id027
    duration: 1.0
  - start:
      pose: &id028 [-0.2577, -0.2968, 27.0]
    end:
      pose: *id028
    duration: 1.0
  - start:
      pose: &id029 [-0.2545, 0.1009, 60.4]
    end:
      pose: *id029
    duration: 1.0
  - start:
      pose: &id030 [-0.1354, -0.1336, 41.7]
    end:
      pose: *id030
    duration: 1.0
  - start:
      pose: &id031 [0.1623, 0.2853, 62.6]
    end:
      pose: *id031
    duration: 1.0
  - start:
      pose: &id032 [0.2916, -0.2694, 59.8]
    end:
      pose: *id032
    duration: 1.0
  - start:
      pose: &id033 [-0.1655, -0.0057, 27.0]
    end:
      pose: *id033
    duration: 1.0
  - start:
      pose: &id034 [-0.4113, 0.03, 44.1]
    end:
      pose: *id034
    duration: 1.0
  - start:
      pose: &id035 [0.1551, -0.3089, 64.6]
    end:
      pose: *id035
    duration: 1.0
  - start:
      pose: &id036 [-0.3027, 0.1896, 35.0]
    end:
      pose: *id036
    duration: 1.0
  - start:
      pose: &id037 [-0.391, -0.3075, 52.1]
    end:
      pose: *id037
    duration: 1.0
  - start:
      pose: &id038 [-0.2031, -0.0117, 61.9]
    end:
      pose: *id038
    duration: 1.0
  - start:
      pose: &id039 [-0.2687, 0.2327, 35.0]
    end:
      pose: *id039
    duration: 1.0
  - start:
      pose: &id040 [-0.2759, -0.1762, 28.7]
    end:
      pose: *id040
    duration: 1.0
  - start:
      pose: &id041 [0.3918, -0.1349, 32.0]
    end:
      pose: *id041
    duration: 1.0
  - start:
      pose: &id042 [0.3514, -0.2577, 49.5]
    end:
      pose: *id042
    duration: 1.0
  - start:
      pose: &id043 [0.3794, -0.3984, 59.2]
    end:
      pose: *id043
    duration: 1.0
  - start:
      pose: &id044 [0.2338, 0.3229, 44.3]
    end:
      pose: *id044
    duration: 1.0
  - start:
      pose: &id045 [-0.1008, 0.4475, 40.0]
    end:
      pose: *id045
    duration: 1.0
  - start:
      pose: &id046 [0.3417, -0.0814, 39.9]
    end:
      pose: *id046
    duration: 1.0
  - start:
      pose: &id047 [-0.1247, -0.44, 36.1]
    end:
      pose: *id047
    duration: 1.0
  - start:
      pose: &id048 [-0.2435, -0.4377, 46.7]
    end:
      pose: *id048
    duration: 1.0
  - start:
      pose: &id049 [-0.052, -0.4749, 31.2]
    end:
      pose: *id049
    duration: 1.0
  - start:
      pose: &id050 [0.3869, 0.1842, 35.4]
    end:
      pose: *id050
    duration: 1.0
  - start:
      pose: &id051 [-0.2844, -0.0956, 54.6]
    end:
      pose: *id051
    duration: 1.0
  - start:
      pose: &id052 [0.192, -0.3102, 38.3]
    end:
      pose: *id052
    duration: 1.0
  - start:
      pose: &id053 [0.2595, -0.1646, 42.6]
    end:
      pose: *id053
    duration: 1.0
  - start:
      pose: &id054 [-0.3894, -0.1332, 62.9]
    end:
      pose: *id054
    duration: 1.0
  - start:
      pose: &id055 [-0.1651, 0.3868, 45.0]
    end:
      pose: *id055
    duration: 1.0
  - start:
      pose: &id056 [0.4139, -0.3611, 56.3]
    end:
      pose: *id056
    duration: 1.0
  - start:
      pose: &id057 [-0.3324, 0.0144, 35.0]
    end:
      pose: *id057
    duration: 1.0
  - start:
      pose: &id058 [-0.1415, 0.3173, 40.9]
    end:
      pose: *id058
    duration: 1.0
  - start:
      pose: &id059 [0.4097, 0.1785, 32.9]
    end:
      pose: *id059
    duration: 1.0
  - start:
      pose: &id060 [-0.2863, 0.3384, 34.8]
    end:
      pose: *id060
    duration: 1.0
  - start:
      pose: &id061 [-0.2119, 0.0844, 33.2]
    end:
      pose: *id061
    duration: 1.0
  - start:
      pose: &id062 [0.4274, -0.1337, 47.8]
    end:
      pose: *id062
    duration: 1.0
  - start:
      pose: &id063 [0.443, 0.0957, 28.4]
    end:
      pose: *id063
    duration: 1.0
  - start:
      pose: &id064 [0.2773, 0.1668, 44.6]
    end:
      pose: *id064
    duration: 1.0
  - start:
      pose: &id065 [0.1389, -0.2386, 37.2]
    end:
      pose: *id065
    duration: 1.0
  - start:
      pose: &id066 [0.0138, -0.4316, 48.5]
    end:
      pose: *id066
    duration: 1.0
  - start:
      pose: &id067 [-0.2859, -0.2461, 61.0]
    end:
      pose: *id067
    duration: 1.0
  - start:
      pose: &id068 [-0.1507, 0.0831, 48.4]
    end:
      pose: *id068
    duration: 1.0
  - start:
      pose: &id069 [-0.3704, 0.1927, 45.8]
    end:
      pose: *id069
    duration: 1.0
  - start:
      pose: &id070 [-0.2587, 0.4878, 37.0]
    end:
      pose: *id070
    duration: 1.0
  - start:
      pose: &id071 [-0.2203, -0.4282, 37.5]
    end:
      pose: *id071
    duration: 1.0
  - start:
      pose: &id072 [0.0545, -0.4609, 36.6]
    end:
      pose: *id072
    duration: 1.0
  - start:
      pose: &id073 [-0.2193, -0.346, 56.7]
    end:
      pose: *id073
    duration: 1.0
  - start:
      pose: &id074 [0.416, 0.4155, 42.6]
    end:
      pose: *id074
    duration: 1.0
  - start:
      pose: &id075 [0.357, -0.0308, 34.5]
    end:
      pose: *id075
    duration: 1.0
  - start:
      pose: &id076 [0.37, 0.3843, 30.1]
    end:
      pose: *id076
    duration: 1.0
  - start:
      pose: &id077 [-0.2597, 0.1601, 57.8]
    end:
      pose: *id077
    duration: 1.0
  - start:
      pose: &id078 [0.1351, 0.0824, 62.8]
    end:
      pose: *id078
    duration: 1.0
  - start:
      pose: &id079 [-0.2792, -0.3752, 39.1]
    end:
      pose: *id079
    duration: 1.0
  - start:
      pose: &id080 [-0.1569, -0.047, 31.9]
    end:
      pose: *id080
    duration: 1.0
  - start:
      pose: &id081 [0.1861, 0.3227, 25.3]
    end:
      pose: *id081
    duration: 1.0
  - start:
      pose: &id082 [0.2064, 0.3391, 34.1]
    end:
      pose: *id082
    duration: 1.0
  - start:
      pose: &id083 [-0.3017, 0.019, 30.9]
    end:
      pose: *id083
    duration: 1.0
  - start:
      pose: &id084 [-0.0379, -0.3938, 26.5]
    end:
      pose: *id084
    duration: 1.0
  - start:
      pose: &id085 [-0.1822, -0.4892, 33.8]
    end:
      pose: *id085
    duration: 1.0
  - start:
      pose: &id086 [-0.038, -0.3481, 36.2]
    end:
      pose: *id086
    duration: 1.0
  - start:
      pose: &id087 [0.2139, -0.1231, 38.7]
    end:
      pose: *id087
    duration: 1.0
  - start:
      pose: &id088 [-0.2398, 0.0316, 64.8]
    end:
      pose: *id088
    duration: 1.0
  - start:
      pose: &id089 [-0.3575, 0.0689, 64.6]
    end:
      pose: *id089
    duration: 1.0
  - start:
      pose: &id090 [0.2062, -0.0334, 42.7]
    end:
      pose: *id090
    duration: 1.0
  - start:
      pose: &id091 [0.4117, 0.1535, 58.1]
    end:
      pose: *id091
    duration: 1.0
  - start:
      pose: &id092 [0.0304, -0.4588, 46.4]
    end:
      pose: *id092
    duration: 1.0
  - start:
      pose: &id093 [0.1168, -0.4116, 44.2]
    end:
      pose: *id093
    duration: 1.0
  - start:
      pose: &id094 [-0.3572, 0.1821, 60.7]
    end:
      pose: *id094
    duration: 1.0
  - start:
      pose: &id095 [-0.3094, 0.3447, 33.9]
    end:
      pose: *id095
    duration: 1.0
  - start:
      pose: &id096 [-0.0204, 0.3666, 39.2]
    end:
      pose: *id096
    duration: 1.0
  - start:
      pose: &id097 [0.2677, -0.0456, 62.7]
    end:
      pose: *id097
    duration: 1.0
  - start:
      pose: &id098 [-0.1449, -0.3543, 41.2]
    end:
      pose: *id098
    duration: 1.0
  - start:
      pose: &id099 [0.1635, 0.0776, 34.7]
    end:
      pose: *id099
    duration: 1.0
  - start:
      pose: &id100 [0.1902, 0.2088, 41.9]
    end:
      pose: *id100
    duration: 1.0
  - start:
      pose: &id101 [-0.1751, -0.302, 40.3]
    end:
      pose: *id101
    duration: 1.0
  - start:
      pose: &id102 [-0.2018, 0.3149, 43.1]
    end:
      pose: *id102
    duration: 1.0
  - start:
      pose: &id103 [-0.364, -0.1499, 44.4]
    end:
      pose: *id103
    duration: 1.0
  - start:
      pose: &id104 [-0.1264, -0.3975, 60.6]
    end:
      pose: *id104
    duration: 1.0
  - start:
      pose: &id105 [-0.3141, 0.229, 42.0]
    end:
      pose: *id105
    duration: 1.0
  - start:
      pose: &id106 [0.2717, 0.1892, 27.9]
    end:
      pose: *id106
    duration: 1.0
  - start:
      pose: &id107 [0.433, 0.0575, 49.1]
    end:
      pose: *id107
    duration: 1.0
  - start:
      pose: &id108 [-0.1414, -0.0109, 27.5]
    end:
      pose: *id108
    duration: 1.0
  - start:
      pose: &id109 [0.237, 0.1434, 34.3]
    end:
      pose: *id109
    duration: 1.0
  - start:
      pose: &id110 [0.2968, 0.0471, 62.2]
    end:
      pose: *id110
    duration: 1.0
  - start:
      pose: &id111 [0.3775, 0.3106, 35.2]
    end:
      pose: *id111
    duration: 1.0
  - start:
      pose: &id112 [-0.1452, -0.4619, 30.1]
    end:
      pose: *id112
    duration: 1.0
  - start:
      pose: &id113 [-0.4399, 0.0871, 49.4]
    end:
      pose: *id113
    duration: 1.0
  - start:
      pose: &id114 [-0.3205, 0.3334, 44.5]
    end:
      pose: *id114
    duration: 1.0
  - start:
      pose: &id115 [0.2733, -0.0892, 44.9]
    end:
      pose: *id115
    duration: 1.0
  - start:
      pose: &id116 [-0.3365, -0.2451, 43.2]
    end:
      pose: *id116
    duration: 1.0
  - start:
      pose: &id117 [0.2313, -0.0973, 25.6]
    end:
      pose: *id117
    duration: 1.0
  - start:
      pose: &id118 [-0.3569, 0.0138, 28.2]
    end:
      pose: *id118
    duration: 1.0
  - start:
      pose: &id119 [0.0039, 0.4446, 33.6]
    end:
      pose: *id119
    duration: 1.0
  - start:
      pose: &id120 [0.4399, -0.1507, 58.4]
    end:
      pose: *id120
    duration: 1.0
  - start:
      pose: &id121 [0.3077, -0.3524, 60.6]
    end:
      pose: *id121
    duration: 1.0
  - start:
      pose: &id122 [-0.3422, 0.2344, 26.8]
    end:
      pose: *id122
    duration: 1.0
  - start:
      pose: &id123 [-0.1798, -0.3681, 49.9]
    end:
      pose: *id123
    duration: 1.0
  - start:
      pose: &id124 [-0.1666, 0.0663, 33.7]
    end:
      pose: *id124
    duration: 1.0
  - start:
      pose: &id125 [-0.0907, 0.4014, 48.9]
    end:
      pose: *id125
    duration: 1.0
  - start:
      pose: &id126 [-0.1495, -0.3903, 34.6]
    end:
      pose: *id126
    duration: 1.0
  - start:
      pose: &id127 [-0.3092, -0.0947, 54.7]
    end:
      pose: *id127
    duration: 1.0
  - start:
      pose: &id128 [-0.1259, 0.3443, 44.4]
    end:
      pose: *id128
    duration: 1.0
  - start:
      pose: &id129 [0.2287, -0.146, 43.2]
    end:
      pose: *id129
    duration: 1.0
  - start:
      pose: &id130 [0.2091, 0.0854, 56.9]
    end:
      pose: *id130
    duration: 1.0
  - start:
      pose: &id131 [-0.2916, -0.1481, 48.3]
    end:
      pose: *id131
    duration: 1.0
  - start:
      pose: &id132 [0.3196, 0.0404, 30.0]
    end:
      pose: *id132
    duration: 1.0
  - start:
      pose: &id133 [0.3549, -0.3547, 57.4]
    end:
      pose: *id133
    duration: 1.0
  - start:
      pose: &id134 [0.3876, -0.2279, 35.6]
    end:
      pose: *id134
    duration: 1.0
  - start:
      pose: &id135 [0.2441, 0.0769, 45.7]
    end:
      pose: *id135
    duration: 1.0
  - start:
      pose: &id136 [0.0638, -0.3895, 29.4]
    end:
      pose: *id136
    duration: 1.0
  - start:
      pose: &id137 [0.431, 0.2028, 49.6]
    end:
      pose: *id137
    duration: 1.0
  - start:
      pose: &id138 [0.0757, -0.4899, 26.1]
    end:
      pose: *id138
    duration: 1.0
  - start:
      pose: &id139 [-0.1824, -0.0188, 44.1]
    end:
      pose: *id139
    duration: 1.0
  - start:
      pose: &id140 [0.2646, -0.1203, 52.2]
    end:
      pose: *id140
    duration: 1.0
  - start:
      pose: &id141 [-0.095, -0.3983, 51.8]
    end:
      pose: *id141
    duration: 1.0
  - start:
      pose: &id142 [-0.4234, 0.0155, 39.7]
    end:
      pose: *id142
    duration: 1.0
  - start:
      pose: &id143 [0.3931, -0.1152, 38.7]
    end:
      pose: *id143
    duration: 1.0
  - start:
      pose: &id144 [-0.2573, -0.0873, 41.5]
    end:
      pose: *id144
    duration: 1.0
  - start:
      pose: &id145 [0.2384, -0.0364, 53.3]
    end:
      pose: *id145
    duration: 1.0
  - start:
      pose: &id146 [-0.4295, 0.2211, 55.5]
    end:
      pose: *id146
    duration: 1.0
  - start:
      pose: &id147 [-0.4387, -0.1491, 50.5]
    end:
      pose: *id147
    duration: 1.0
  - start:
      pose: &id148 [0.2552, 0.1196, 56.3]
    end:
      pose: *id148
    duration: 1.0
  - start:
      pose: &id149 [-0.3978, -0.2127, 47.9]
    end:
      pose: *id149
    duration: 1.0
  - start:
      pose: &id150 [0.1499, 0.0178, 58.2]
    end:
      pose: *id150
    duration: 1.0
  - start:
      pose: &id151 [0.255, 0.2847, 28.3]
    end:
      pose: *id151
    duration: 1.0
  - start:
      pose: &id152 [0.4447, 0.0705, 44.1]
    end:
      pose: *id152
    duration: 1.0
  - start:
      pose: &id153 [0.4291, -0.0313, 29.8]
    end:
      pose: *id153
    duration: 1.0
  - start:
      pose: &id154 [0.3538, 0.3996, 41.1]
    end:
      pose: *id154
    duration: 1.0
  - start:
      pose: &id155 [0.3718, 0.0891, 62.1]
    end:
      pose: *id155
    duration: 1.0
  - start:
      pose: &id156 [0.2253, -0.3656, 50.8]
    end:
      pose: *id156
    duration: 1.0
  - start:
      pose: &id157 [-0.2872, 0.1647, 36.1]
    end:
      pose: *id157
    duration: 1.0
  - start:
      pose: &id158 [-0.2324, 0.0515, 46.0]
    end:
      pose: *id158
    duration: 1.0
  - start:
      pose: &id159 [0.3112, 0.3207, 62.4]
    end:
      pose: *id159
    duration: 1.0
  - start:
      pose: &id160 [-0.1616, -0.286, 51.6]
    end:
      pose: *id160
    duration: 1.0
  - start:
      pose: &id161 [0.2108, -0.2397, 51.6]
    end:
      pose: *id161
    duration: 1.0
  - start:
      pose: &id162 [-0.2467, 0.3855, 40.9]
    end:
      pose: *id162
    duration: 1.0
  - start:
      pose: &id163 [-0.0241, -0.3321, 43.6]
    end:
      pose: *id163
    duration: 1.0
  - start:
      pose: &id164 [-0.2007, 0.2838, 30.4]
    end:
      pose: *id164
    duration: 1.0
  - start:
      pose: &id165 [0.1392, 0.0628, 30.9]
    end:
      pose: *id165
    duration: 1.0
  - start:
      pose: &id166 [-0.3564, 0.1052, 61.8]
    end:
      pose: *id166
    duration: 1.0
  - start:
      pose: &id167 [-0.3764, -0.0781, 39.8]
    end:
      pose: *id167
    duration: 1.0
  - start:
      pose: &id168 [-0.43, 0.1242, 43.5]
    end:
      pose: *id168
    duration: 1.0
  - start:
      pose: &id169 [0.1734, -0.3775, 50.3]
    end:
      pose: *id169
    duration: 1.0
  - start:
      pose: &id170 [-0.4486, -0.2137, 42.4]
    end:
      pose: *id170
    duration: 1.0
  - start:
      pose: &id171 [0.1328, -0.0502, 54.2]
    end:
      pose: *id171
    duration: 1.0
  - start:
      pose: &id172 [-0.0249, -0.4018, 64.0]
    end:
      pose: *id172
    duration: 1.0
  - start:
      pose: &id173 [-0.2578, -0.3269, 47.2]
    end:
      pose: *id173
    duration: 1.0
  - start:
      pose: &id174 [0.2562, 0.0662, 47.7]
    end:
      pose: *id174
    duration: 1.0
  - start:
      pose: &id175 [-0.2117, -0.1372, 64.9]
    end:
      pose: *id175
    duration: 1.0
  - start:
      pose: &id176 [0.3601, -0.2171, 43.5]
    end:
      pose: *id176
    duration: 1.0
  - start:
      pose: &id177 [0.1681, -0.2927, 38.5]
    end:
      pose: *id177
    duration: 1.0
  - start:
      pose: &id178 [-0.1837, -0.3998, 27.7]
    end:
      pose: *id178
    duration: 1.0
  - start:
      pose: &id179 [0.3126, -0.0693, 32.7]
    end:
      pose: *id179
    duration: 1.0
  - start:
      pose: &id180 [-0.0584, 0.3627, 27.3]
    end:
      pose: *id180
    duration: 1.0
  - start:
      pose: &id181 [0.0226, 0.4507, 63.5]
    end:
      pose: *id181
    duration: 1.0
  - start:
      pose: &id182 [0.4335, 0.2984, 35.7]
    end:
      pose: *id182
    duration: 1.0
  - start:
      pose: &id183 [-0.2999, 0.2891, 37.2]
    end:
      pose: *id183
    duration: 1.0
  - start:
      pose: &id184 [0.3218, 0.2828, 45.5]
    end:
      pose: *id184
    duration: 1.0
  - start:
      pose: &id185 [-0.2837, 0.1951, 46.9]
    end:
      pose: *id185
    duration: 1.0
  - start:
      pose: &id186 [0.2065, 0.1746, 56.6]
    end:
      pose: *id186
    duration: 1.0
  - start:
      pose: &id187 [0.0193, -0.4876, 31.3]
    end:
      pose: *id187
    duration: 1.0
  - start:
      pose: &id188 [-0.3848, 0.1493, 48.4]
    end:
      pose: *id188
    duration: 1.0
  - start:
      pose: &id189 [-0.2309, -0.1952, 57.6]
    end:
      pose: *id189
    duration: 1.0
  - start:
      pose: &id190 [0.1386, 0.2503, 34.4]
    end:
      pose: *id190
    duration: 1.0
  - start:
      pose: &id191 [-0.3295, -0.0274, 61.2]
    end:
      pose: *id191
    duration: 1.0
  - start:
      pose: &id192 [-0.2166, 0.2625, 53.1]
    end:
      pose: *id192
    duration: 1.0
  - start:
      pose: &id193 [-0.2599, -0.2394, 40.6]
    end:
      pose: *id193
    duration: 1.0
  - start:
      pose: &id194 [0.3207, 0.1644, 46.7]
    end:
      pose: *id194
    duration: 1.0
  - start:
      pose: &id195 [0.3789, -0.313, 52.9]
    end:
      pose: *id195
    duration: 1.0
  - start:
      pose: &id196 [-0.2206, -0.3853, 43.2]
    end:
      pose: *id196
    duration: 1.0
  - start:
      pose: &id197 [0.1696, -0.2082, 60.9]
    end:
      pose: *id197
    duration: 1.0
  - start:
      pose: &id198 [0.2704, -0.2291, 49.1]
    end:
      pose: *id198
    duration: 1.0
  - start:
      pose: &id199 [0.1407, -0.3634, 51.0]
    end:
      pose: *id199
    duration: 1.0
  - start:
      pose: &id200 [0.1132, 0.371, 36.9]
    end:
      pose: *id200
    duration: 1.0
